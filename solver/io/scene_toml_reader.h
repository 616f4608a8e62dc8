#pragma once
// The pieces of the scene-file reader (solver/io/scene_toml.cpp) that its per-module parts share:
// a checked-number range, value description for messages and the table Reader that rejects unknown
// keys. Host-only, internal to pbpm_solver_io (it includes toml++).
#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/error.h"
#include "solver/io/scene_toml.h"

namespace pbpm::scene_toml_detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// For messages: shortest round-trip text, no forced ".0".
inline std::string show(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

// A numeric range; `expected` reads "a finite number > 0".
struct Range {
  double lo = -kInf, hi = kInf;
  bool loOpen = false, hiOpen = false;
  bool ok(double v) const {
    return std::isfinite(v) && (loOpen ? v > lo : v >= lo) && (hiOpen ? v < hi : v <= hi);
  }
  std::string expected() const {
    std::string s = "a finite number";
    if (lo > -kInf && hi < kInf)
      return s + " in " + (loOpen ? "(" : "[") + show(lo) + ", " + show(hi) + (hiOpen ? ")" : "]");
    if (lo > -kInf) s += (loOpen ? " > " : " >= ") + show(lo);
    if (hi < kInf) s += (hiOpen ? " < " : " <= ") + show(hi);
    return s;
  }
};
inline const Range kAny{};
inline const Range kPositive{0, kInf, true, false};
inline const Range kNonNegative{0, kInf, false, false};

inline std::string describe(const toml::node& n) {
  if (auto v = n.value<double>(); v && (n.is_floating_point() || n.is_integer())) return show(*v);
  if (n.is_string()) return "'" + *n.value<std::string>() + "'";
  if (n.is_boolean()) return *n.value<bool>() ? "true" : "false";
  if (n.is_array()) return "an array";
  if (n.is_table()) return "a table";
  return "a date/time";
}

inline std::string lineOf(const toml::node& n) {
  const auto& src = n.source();
  return src.begin.line ? " (line " + std::to_string(src.begin.line) + ")" : "";
}

// One TOML table being read: tracks which keys were used, so finish() can reject the rest.
class Reader {
public:
  Reader(const toml::table& t, std::string path, const std::string& where) : t_(t), path_(std::move(path)), where_(where) {}

  std::string key(const std::string& k) const { return path_.empty() ? k : path_ + "." + k; }
  [[noreturn]] void fail(const std::string& k, const toml::node& n, const std::string& expected) const {
    throw InputError(where_ + ": " + key(k) + " is " + describe(n) + "; expected " + expected + lineOf(n));
  }
  [[noreturn]] void failText(const std::string& k, const std::string& what) const {
    throw InputError(where_ + ": " + key(k) + ": " + what + lineOf(t_));
  }
  const toml::node* get(const std::string& k) {
    used_.insert(k);
    return t_.get(k);
  }
  bool has(const std::string& k) const { return t_.contains(k); }

  double number(const std::string& k, double def, const Range& r = kAny) {
    const toml::node* n = get(k);
    if (!n) return def;
    return numberOf(k, *n, r);
  }
  std::optional<double> optNumber(const std::string& k, const Range& r = kAny) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    return numberOf(k, *n, r);
  }
  double numberOf(const std::string& k, const toml::node& n, const Range& r) const {
    if (!(n.is_floating_point() || n.is_integer())) fail(k, n, r.expected());
    const double v = *n.value<double>();
    if (!r.ok(v)) fail(k, n, r.expected());
    return v;
  }
  std::uint64_t count(const std::string& k, std::uint64_t def, std::int64_t min = 0) {
    const toml::node* n = get(k);
    if (!n) return def;
    const std::string expected = "an integer >= " + std::to_string(min);
    if (!n->is_integer() || *n->value<std::int64_t>() < min) fail(k, *n, expected);
    return static_cast<std::uint64_t>(*n->value<std::int64_t>());
  }
  bool boolean(const std::string& k, bool def) {
    const toml::node* n = get(k);
    if (!n) return def;
    if (!n->is_boolean()) fail(k, *n, "true or false");
    return *n->value<bool>();
  }
  std::string string(const std::string& k, const std::string& def) {
    const toml::node* n = get(k);
    if (!n) return def;
    if (!n->is_string()) fail(k, *n, "a string");
    return *n->value<std::string>();
  }
  // An array of strings; nullopt when absent.
  std::optional<std::vector<std::string>> optStrings(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    const toml::array* a = n->as_array();
    if (!a) fail(k, *n, "an array of strings");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      if (!e.is_string())
        throw InputError(where_ + ": " + key(k) + "[" + std::to_string(i) + "] is " + describe(e) +
                         "; expected a string" + lineOf(e));
      out.push_back(*e.value<std::string>());
    }
    return out;
  }
  std::optional<Vec3d> optVec3(const std::string& k, bool nonZero = false) {
    const toml::node* n = get(k);
    if (!n) return std::nullopt;
    const char* expected = nonZero ? "an array of 3 finite numbers, not all 0" : "an array of 3 finite numbers";
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(k, *n, expected);
    double c[3];
    for (int i = 0; i < 3; ++i) {
      const toml::node& e = *a->get(i);
      if (!(e.is_floating_point() || e.is_integer()) || !std::isfinite(*e.value<double>()))
        throw InputError(where_ + ": " + key(k) + "[" + std::to_string(i) + "] is " + describe(e) + "; expected " +
                         expected + lineOf(e));
      c[i] = *e.value<double>();
    }
    const Vec3d v{c[0], c[1], c[2]};
    if (nonZero && !(norm(v) > 0)) fail(k, *n, expected);
    return v;
  }
  Vec3d vec3(const std::string& k, const Vec3d& def, bool nonZero = false) { return optVec3(k, nonZero).value_or(def); }

  const toml::table* table(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return nullptr;
    if (!n->is_table()) fail(k, *n, "a table ([" + key(k) + "])");
    return n->as_table();
  }
  // [[k]] entries (an empty list when absent).
  std::vector<const toml::table*> tables(const std::string& k) {
    std::vector<const toml::table*> out;
    const toml::node* n = get(k);
    if (!n) return out;
    const toml::array* a = n->as_array();
    if (!a) fail(k, *n, "an array of tables ([[" + key(k) + "]])");
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::table* t = a->get(i)->as_table();
      if (!t)
        throw InputError(where_ + ": " + key(k) + "[" + std::to_string(i) + "] is " + describe(*a->get(i)) +
                         "; expected a table ([[" + key(k) + "]])" + lineOf(*a->get(i)));
      out.push_back(t);
    }
    return out;
  }

  // Rejects every key that was not read (typos). Lists what is allowed.
  void finish(const std::vector<std::string>& allowed) const {
    for (const auto& [k, v] : t_) {
      const std::string name(k.str());
      if (used_.count(name)) continue;
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw InputError(where_ + ": unknown key '" + key(name) + "'" + lineOf(v) + "; expected one of: " + list);
    }
  }

  const std::string& where() const { return where_; }
  const std::string& path() const { return path_; }
  const toml::table& raw() const { return t_; }

private:
  const toml::table& t_;
  std::string path_;
  const std::string& where_;
  std::set<std::string> used_;
};

inline std::string indexed(const std::string& k, std::size_t i) { return k + "[" + std::to_string(i) + "]"; }

// [thermal], [chemistry], [shrinkage] (scene_toml_conversion.cpp).
void readConversion(Reader& top, RunConfig& c);

}  // namespace pbpm::scene_toml_detail
