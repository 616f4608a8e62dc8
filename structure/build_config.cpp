#include "structure/build_config.h"

#include <toml++/toml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "imaging/ct_io.h"

namespace pbpm {
namespace {

// Shortest decimal text that reads back as exactly v.
std::string g17(double v) {
  char b[40];
  for (int prec = 6; prec <= 17; ++prec) {
    std::snprintf(b, sizeof b, "%.*g", prec, v);
    if (std::strtod(b, nullptr) == v || std::isnan(v)) break;
  }
  return b;
}

[[noreturn]] void bad(const std::string& where, const std::string& key, const std::string& text,
                      const std::string& expected) {
  throw InputError(where + ": " + key + " is '" + text + "'; expected " + expected);
}

bool parseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  while (end && *end == ' ') ++end;
  if (!end || *end != '\0' || errno == ERANGE) return false;
  *v = x;
  return true;
}

// A number is metres (any sign, NaN kept for validate() to name); otherwise a length with a unit.
double parseLen(const std::string& s, const std::string& where, const std::string& key) {
  double v;
  if (parseNumber(s, &v)) return v;
  std::string t = s;
  bool neg = false;
  if (!t.empty() && t[0] == '-') {
    neg = true;
    t = t.substr(1);
  }
  try {
    const double x = parseLength(t, where + ": " + key);
    return neg ? -x : x;
  } catch (const InputError&) {
    bad(where, key, s, "a length such as 130um, 0.5mm or a number in metres");
  }
}

struct Entry {
  ParamInfo info;
  std::function<void(BuildParams&, const std::string&, const std::string&)> set;
  std::function<std::string(const BuildParams&)> get;
};

template <class F>
Entry length(std::string key, std::string alias, std::string help, F field) {
  Entry e{{key, alias, "length", help, {}}, nullptr, nullptr};
  e.set = [field, key](BuildParams& p, const std::string& s, const std::string& w) { field(p) = parseLen(s, w, key); };
  e.get = [field](const BuildParams& p) {
    BuildParams q = p;
    return g17(field(q)) + " m";
  };
  return e;
}

template <class F>
Entry number(std::string key, std::string alias, std::string help, F field) {
  Entry e{{key, alias, "number", help, {}}, nullptr, nullptr};
  e.set = [field, key](BuildParams& p, const std::string& s, const std::string& w) {
    double v;
    if (!parseNumber(s, &v)) bad(w, key, s, "a number");
    field(p) = v;
  };
  e.get = [field](const BuildParams& p) {
    BuildParams q = p;
    return g17(field(q));
  };
  return e;
}

template <class F>
Entry integer(std::string key, std::string alias, std::string help, F field) {
  Entry e{{key, alias, "integer", help, {}}, nullptr, nullptr};
  e.set = [field, key](BuildParams& p, const std::string& s, const std::string& w) {
    double v;
    if (!parseNumber(s, &v) || v != std::floor(v) || std::abs(v) > 2e9) bad(w, key, s, "an integer");
    field(p) = int(v);
  };
  e.get = [field](const BuildParams& p) {
    BuildParams q = p;
    return std::to_string(field(q));
  };
  return e;
}

template <class F>
Entry boolean(std::string key, std::string alias, std::string help, F field) {
  Entry e{{key, alias, "bool", help, {}}, nullptr, nullptr};
  e.set = [field, key](BuildParams& p, const std::string& s, const std::string& w) {
    if (s == "true" || s == "yes" || s == "1") field(p) = true;
    else if (s == "false" || s == "no" || s == "0") field(p) = false;
    else bad(w, key, s, "true or false");
  };
  e.get = [field](const BuildParams& p) {
    BuildParams q = p;
    return std::string(field(q) ? "true" : "false");
  };
  return e;
}

template <class E, class F>
Entry choice(std::string key, std::string help, std::vector<std::pair<std::string, E>> names, F field) {
  Entry e{{key, "", "choice", help, {}}, nullptr, nullptr};
  for (const auto& n : names) e.info.choices.push_back(n.first);
  e.set = [field, key, names](BuildParams& p, const std::string& s, const std::string& w) {
    for (const auto& n : names)
      if (n.first == s) {
        field(p) = n.second;
        return;
      }
    std::string all;
    for (const auto& n : names) all += (all.empty() ? "" : ", ") + n.first;
    bad(w, key, s, "one of " + all);
  };
  e.get = [field, names](const BuildParams& p) {
    BuildParams q = p;
    for (const auto& n : names)
      if (n.second == field(q)) return n.first;
    return std::string("?");
  };
  return e;
}

const std::vector<Entry>& entries() {
  using K = HullParams::Kind;
  using M = NormalizeParams::Mode;
  static const std::vector<Entry> table = [] {
    std::vector<Entry> t;
    {
      Entry e{{"seed", "seed", "integer", "random seed of the packing (same seed -> same structure)", {}}, nullptr, nullptr};
      e.set = [](BuildParams& p, const std::string& s, const std::string& w) {
        errno = 0;
        char* end = nullptr;
        const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
        if (s.empty() || s[0] == '-' || *end != '\0' || errno == ERANGE) bad(w, "seed", s, "an integer in [0, 2^64)");
        p.seed = v;
      };
      e.get = [](const BuildParams& p) { return std::to_string(p.seed); };
      t.push_back(e);
    }
    t.push_back(choice<K>("hull.kind", "pellet hull: mask (closed CT mask) or cylinder", {{"mask", K::Mask}, {"cylinder", K::Cylinder}},
                          [](BuildParams& p) -> K& { return p.hull.kind; }));
    t.push_back(length("hull.closing_diameter", "", "mask hull: ball that closes pores open to the outside (m)",
                       [](BuildParams& p) -> double& { return p.hull.closingDiameter; }));
    t.push_back(integer("hull.cell_factor", "", "mask hull: cell of the signed-distance grid (voxels)",
                        [](BuildParams& p) -> int& { return p.hull.cellFactor; }));
    t.push_back(length("hull.diameter", "", "cylinder hull: diameter (m; DESIGN.md pellet)",
                       [](BuildParams& p) -> double& { return p.hull.diameter; }));
    t.push_back(length("hull.length", "", "cylinder hull: length along z (m; the phantom's)",
                       [](BuildParams& p) -> double& { return p.hull.length; }));
    {
      Entry e{{"hull.centre", "", "lengths3", "cylinder hull: centre x y z (m)", {}}, nullptr, nullptr};
      e.set = [](BuildParams& p, const std::string& s, const std::string& w) {
        if (s == "volume centre") {
          p.hull.centreGiven = false;
          return;
        }
        // "x, y, z" (each with its own unit, as TOML arrays arrive) or "x y z [m]"
        std::vector<std::string> parts;
        if (s.find(',') != std::string::npos) {
          std::istringstream in(s);
          for (std::string part; std::getline(in, part, ',');) {
            const auto a = part.find_first_not_of(' '), z = part.find_last_not_of(' ');
            parts.push_back(a == std::string::npos ? "" : part.substr(a, z - a + 1));
          }
        } else {
          std::istringstream in(s);
          for (std::string part; in >> part;)
            if (part != "m") parts.push_back(part);  // the canonical form ends with the unit
        }
        std::vector<double> v;
        for (const auto& part : parts) v.push_back(parseLen(part, w, "hull.centre"));
        if (v.size() != 3) bad(w, "hull.centre", s, "three coordinates x y z");
        p.hull.centre = {v[0], v[1], v[2]};
        p.hull.centreGiven = true;
      };
      e.get = [](const BuildParams& p) {
        if (!p.hull.centreGiven) return std::string("volume centre");
        return g17(p.hull.centre[0]) + " " + g17(p.hull.centre[1]) + " " + g17(p.hull.centre[2]) + " m";
      };
      t.push_back(e);
    }
    t.push_back(length("packing.radius", "radius", "primary particle radius (m; paper: 130 um)",
                       [](BuildParams& p) -> double& { return p.packing.radius; }));
    t.push_back(number("packing.porosity", "porosity", "packing porosity in the hull (paper: 0.36)",
                       [](BuildParams& p) -> double& { return p.packing.porosity; }));
    t.push_back(number("packing.nominal_density_ratio", "", "FBA start: nominal / target packing fraction (Bezrukov et al. 2002: 1.2)",
                       [](BuildParams& p) -> double& { return p.packing.nominalDensityRatio; }));
    t.push_back(number("packing.contraction_rate", "", "FBA contraction of the nominal diameter per iteration (x 0.5^j d_out0)",
                       [](BuildParams& p) -> double& { return p.packing.contractionRate; }));
    t.push_back(number("packing.relaxation", "", "FBA fraction of each overlap removed per iteration",
                       [](BuildParams& p) -> double& { return p.packing.relaxation; }));
    t.push_back(number("packing.target_mean_overlap", "", "stop when the mean pair overlap / r is below this",
                       [](BuildParams& p) -> double& { return p.packing.targetMeanOverlap; }));
    t.push_back(number("packing.target_max_overlap", "", "... and the largest pair or wall overlap / r below this",
                       [](BuildParams& p) -> double& { return p.packing.targetMaxOverlap; }));
    t.push_back(integer("packing.max_iterations", "", "FBA iteration limit",
                        [](BuildParams& p) -> int& { return p.packing.maxIterations; }));
    t.push_back(number("packing.skin", "", "Verlet-list skin, in particle diameters",
                       [](BuildParams& p) -> double& { return p.packing.skin; }));
    t.push_back(number("carving.max_pore_fraction", "", "delete particles with more pore voxels than this (paper: 0.9)",
                       [](BuildParams& p) -> double& { return p.carving.maxPoreFraction; }));
    {
      Entry e = boolean("outside_is_pore", "", "voxels outside the CT volume count as pore (carving and trimming)",
                        [](BuildParams& p) -> bool& { return p.carving.outsideIsPore; });
      auto set = e.set;
      e.set = [set](BuildParams& p, const std::string& s, const std::string& w) {
        set(p, s, w);
        p.trimming.outsideIsPore = p.carving.outsideIsPore;
      };
      t.push_back(e);
    }
    t.push_back(length("bonding.max_gap", "max-gap", "bond every pair with a surface gap below this (m; paper: 130 um)",
                       [](BuildParams& p) -> double& { return p.bonding.maxGap; }));
    t.push_back(number("bonding.initial_radius_factor", "", "initial bond radius / smaller particle radius",
                       [](BuildParams& p) -> double& { return p.bonding.initialRadiusFactor; }));
    t.push_back(number("bonding.target_ratio", "target-bond-ratio",
                       "bonds per particle to aim for (0: off): the gap is chosen to give it and max_gap is ignored",
                       [](BuildParams& p) -> double& { return p.bonding.targetRatio; }));
    t.push_back(number("trimming.max_pore_fraction", "", "shrink bonds until their pore fraction is below this (paper: 0.05)",
                       [](BuildParams& p) -> double& { return p.trimming.maxPoreFraction; }));
    t.push_back(number("trimming.min_diameter_voxels", "", "delete bonds whose final diameter is at most this (paper: 2 voxels)",
                       [](BuildParams& p) -> double& { return p.trimming.minDiameterVoxels; }));
    t.push_back(choice<M>("normalize.mode", "flux normalization: per-axis factors, one global factor, or off",
                          {{"per-axis", M::PerAxis}, {"global", M::Global}, {"off", M::Off}},
                          [](BuildParams& p) -> M& { return p.normalize.mode; }));
    t.push_back(number("normalize.tolerance", "", "accepted |flux - 1| per axis (the issue: 0.02)",
                       [](BuildParams& p) -> double& { return p.normalize.tolerance; }));
    t.push_back(integer("normalize.max_iterations", "", "flux evaluations after the first",
                        [](BuildParams& p) -> int& { return p.normalize.maxIterations; }));
    t.push_back(length("surface.probe_diameter", "", "bed-material probe sphere of the surface detection (m; paper: 100 um)",
                       [](BuildParams& p) -> double& { return p.surface.probeDiameter; }));
    t.push_back(choice<AreaRule>("surface.area_rule", "area per boundary voxel: normal (voxel^2/|n|_inf) or count (voxel^2, the paper)",
                                 {{"normal", AreaRule::NormalWeighted}, {"count", AreaRule::Count}},
                                 [](BuildParams& p) -> AreaRule& { return p.surface.rule; }));
    return t;
  }();
  return table;
}

const Entry& find(const std::string& key, const std::string& where) {
  for (const Entry& e : entries())
    if (e.info.key == key) return e;
  throw InputError(where + ": unknown parameter '" + key + "'; expected one of the keys listed by `ct2bpm build --help` (docs/structure.md)");
}

std::string nodeText(const toml::node& n, const std::string& where, const std::string& key) {
  if (auto v = n.as_string()) return v->get();
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_floating_point()) return g17(v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (auto a = n.as_array()) {
    std::string out;
    for (const toml::node& x : *a) out += (out.empty() ? "" : ", ") + nodeText(x, where, key);
    return out;
  }
  throw InputError(where + ": " + key + " has an unsupported value type; expected a number, string, boolean or array");
}

void applyTable(BuildParams& p, const toml::table& t, const std::string& prefix, const std::string& where) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix + std::string(k.str());
    if (const toml::table* sub = v.as_table()) {
      applyTable(p, *sub, key + ".", where);
      continue;
    }
    find(key, where).set(p, nodeText(v, where, key), where);
  }
}

}  // namespace

const std::vector<ParamInfo>& parameterList() {
  static const std::vector<ParamInfo> list = [] {
    std::vector<ParamInfo> l;
    for (const Entry& e : entries()) l.push_back(e.info);
    return l;
  }();
  return list;
}

void setParameter(BuildParams& p, const std::string& key, const std::string& text, const std::string& where) {
  find(key, where).set(p, text, where);
}

std::string getParameter(const BuildParams& p, const std::string& key) { return find(key, "getParameter").get(p); }

void applyConfigFile(BuildParams& p, const std::string& path) {
  toml::table t;
  try {
    t = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    std::string msg = path;
    if (src.begin.line > 0) msg += ":" + std::to_string(src.begin.line) + ":" + std::to_string(src.begin.column);
    throw InputError(msg + ": " + std::string(e.description()) + "; expected a TOML configuration file");
  }
  applyTable(p, t, "", path);
}

std::map<std::string, std::string> parameterAttributes(const BuildParams& p) {
  std::map<std::string, std::string> a;
  for (const Entry& e : entries()) a["param." + e.info.key] = e.get(p);
  return a;
}

}  // namespace pbpm
