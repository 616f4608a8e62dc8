#include "apps/pelletbpm/sweep.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "analysis/report.h"
#include "apps/pelletbpm/stages.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/sha256.h"

namespace fs = std::filesystem;

namespace pbpm::study {

std::vector<std::string> csvFields(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  for (const char c : line + ",") {
    if (c == ',') {
      const auto b = cur.find_first_not_of(" \t\r"), e = cur.find_last_not_of(" \t\r");
      f.push_back(b == std::string::npos ? std::string() : cur.substr(b, e - b + 1));
      cur.clear();
    } else {
      cur += c;
    }
  }
  return f;
}

// A sweep table's value as TOML: integer, float, boolean or string.
void setValue(toml::table& t, const std::string& dotted, const std::string& value, const std::string& where) {
  toml::table* cur = &t;
  std::string rest = dotted;
  for (std::size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1)) {
    const std::string k = rest.substr(0, dot);
    if (!(*cur)[k]) cur->insert(k, toml::table{});
    cur = (*cur)[k].as_table();
    if (!cur) throw InputError(where + ": '" + dotted + "': '" + k + "' is not a table");
  }
  char* end = nullptr;
  const long long i = std::strtoll(value.c_str(), &end, 10);
  if (!value.empty() && end && *end == 0) return (void)cur->insert_or_assign(rest, i);
  const double d = std::strtod(value.c_str(), &end);
  if (!value.empty() && end && *end == 0) return (void)cur->insert_or_assign(rest, d);
  if (value == "true" || value == "false") return (void)cur->insert_or_assign(rest, value == "true");
  cur->insert_or_assign(rest, value);
}

SweepTask applySweepRow(toml::table& t, const std::string& sweep, long taskId) {
  SweepTask task;
  std::ifstream in(sweep);
  if (!in) throw InputError("--sweep '" + sweep + "' cannot be read");
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos && line[0] != '#') rows.push_back(csvFields(line));
  if (rows.size() < 2) throw InputError("--sweep " + sweep + ": expected a header of keys and at least one row");
  if (taskId >= long(rows.size()) - 1)
    throw InputError("--task-id " + std::to_string(taskId) + ": " + sweep + " has " + std::to_string(rows.size() - 1) +
                     " rows (0 .. " + std::to_string(rows.size() - 2) + ")");
  const auto& head = rows[0];
  const auto& row = rows[std::size_t(taskId) + 1];
  if (row.size() != head.size())
    throw InputError(sweep + ": row " + std::to_string(taskId) + " has " + std::to_string(row.size()) +
                     " fields; the header has " + std::to_string(head.size()));
  std::ostringstream canon;
  nlohmann::json values = nlohmann::json::object();
  for (std::size_t c = 0; c < head.size(); ++c) {
    const std::string& key = head[c];
    if (key.rfind("run.", 0) == 0) {
      const auto dot = key.find('.', 4);
      if (dot == std::string::npos) throw InputError(sweep + ": column '" + key + "': expected run.<name>.<scene key>");
      task.sceneOverrides[key.substr(4, dot - 4)].push_back({key.substr(dot + 1), row[c]});
    } else if (key == "name" || key == "out") {
      throw InputError(sweep + ": column '" + key + "': the name and out of a sweep are the study's");
    } else {
      setValue(t, key, row[c], sweep);
    }
    values[key] = row[c];
    canon << key << "=" << row[c] << "\n";
  }
  task.taskJson = nlohmann::json{{"task_id", taskId}, {"sweep", fs::absolute(sweep).string()}, {"values", values}}.dump(2) + "\n";
  std::ostringstream st;
  st << t;  // the resolved study
  const std::string text = st.str() + "\n" + canon.str();
  task.folder = "task-" + sha256Hex(text.data(), text.size()).substr(0, 12);
  return task;
}

// --aggregate DIR: one row per task folder (task-*/task.json) with the sweep's values and each
// stage's main numbers (comparisons' metrics.json, runs' last history row) -> DIR/aggregate.csv;
// with --metric and --by, DIR/aggregate.svg: the metric's mean, min and max over the tasks that
// share a value of --by (seeds, realizations). Returns the number of tasks.
std::size_t aggregate(const fs::path& dir, const std::string& metric, const std::string& by) {
  std::vector<fs::path> tasks;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory() && fs::is_regular_file(e.path() / "task.json")) tasks.push_back(e.path());
  if (tasks.empty()) throw InputError("--aggregate '" + dir.string() + "': no task-*/task.json in it; expected the output folder of a sweep");
  std::vector<std::map<std::string, std::string>> rows;
  std::vector<std::string> columns = {"task", "task_id"};
  const auto add = [&](std::map<std::string, std::string>& row, const std::string& k, const std::string& v) {
    if (std::find(columns.begin(), columns.end(), k) == columns.end()) columns.push_back(k);
    row[k] = v;
  };
  const auto num = [](const nlohmann::json& j) {
    std::ostringstream o;
    o.precision(10);
    if (j.is_number()) o << j.get<double>();
    else if (j.is_string()) return j.get<std::string>();
    else return std::string();
    return o.str();
  };
  for (const fs::path& task : tasks) {
    std::map<std::string, std::string> row;
    const nlohmann::json tj = nlohmann::json::parse(readText(task / "task.json"), nullptr, false);
    if (tj.is_discarded()) throw InputError((task / "task.json").string() + ": not valid JSON");
    add(row, "task", task.filename().string());
    add(row, "task_id", num(tj["task_id"]));
    for (const auto& [k, v] : tj["values"].items()) add(row, k, num(v));
    std::vector<fs::path> stageDirs;
    for (const auto& e : fs::directory_iterator(task))
      if (e.is_directory()) stageDirs.push_back(e.path());
    std::sort(stageDirs.begin(), stageDirs.end());
    for (const fs::path& sd : stageDirs) {
      const std::string n = sd.filename().string();
      const auto cut = n.find('-', 3);  // NN-kind-name
      if (n.size() < 4 || cut == std::string::npos) continue;
      const std::string kind = n.substr(3, cut - 3), rn = n.substr(cut + 1);
      if (kind == "compare" && fs::is_regular_file(sd / "metrics.json")) {
        const nlohmann::json m = nlohmann::json::parse(readText(sd / "metrics.json"), nullptr, false);
        if (m.is_discarded()) continue;
        for (const char* k : {"porosity_ct", "porosity_model", "porosity_model_with_particle_porosity",
                              "open_porosity_model", "dice_pores"})
          if (m.contains(k)) add(row, rn + "." + k, num(m[k]));
        if (m.contains("pore_sizes_model")) add(row, rn + ".pore_d50_model_m", num(m["pore_sizes_model"]["d50_m"]));
        if (m.contains("compression"))
          for (const char* k : {"peak_force_N", "peak_strain", "final_broken_fraction", "mean_broken_fraction_per_percent_strain"})
            add(row, rn + "." + k, num(m["compression"][k]));
      } else if (kind == "run" && fs::is_regular_file(sd / "results.history.csv")) {
        std::ifstream h(sd / "results.history.csv");
        std::string head, line, last;
        std::getline(h, head);
        while (std::getline(h, line))
          if (!line.empty()) last = line;
        const std::vector<std::string> names = csvFields(head), values = csvFields(last);
        for (std::size_t c = 0; c < names.size() && c < values.size(); ++c) {
          const std::string col = names[c].substr(0, names[c].find(" ["));
          if (col == "time" || col == "mass_ratio" || col == "broken_bonds" || col == "fragments" ||
              col == "largest_fragment_fraction" || col == "core_temperature")
            add(row, rn + "." + col, values[c]);
        }
      }
    }
    rows.push_back(row);
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
    return std::strtol(a.at("task_id").c_str(), nullptr, 10) < std::strtol(b.at("task_id").c_str(), nullptr, 10);
  });
  {
    std::ostringstream f;
    for (std::size_t c = 0; c < columns.size(); ++c) f << (c ? "," : "") << columns[c];
    f << "\n";
    for (const auto& r : rows) {
      for (std::size_t c = 0; c < columns.size(); ++c) f << (c ? "," : "") << (r.count(columns[c]) ? r.at(columns[c]) : "");
      f << "\n";
    }
    writeFileAtomically(dir / "aggregate.csv", f.str());
  }
  if (!metric.empty() && !by.empty()) {
    if (std::find(columns.begin(), columns.end(), metric) == columns.end() ||
        std::find(columns.begin(), columns.end(), by) == columns.end())
      throw InputError("--metric " + metric + " / --by " + by + ": not columns of aggregate.csv");
    std::map<double, std::vector<double>> groups;
    for (const auto& r : rows)
      if (r.count(metric) && r.count(by) && !r.at(metric).empty())
        groups[std::strtod(r.at(by).c_str(), nullptr)].push_back(std::strtod(r.at(metric).c_str(), nullptr));
    report::Series mean{"mean", "#1f77b4", {}, {}}, lo{"min", "#aaaaaa", {}, {}}, hi{"max", "#aaaaaa", {}, {}};
    for (const auto& [x, v] : groups) {
      double sum = 0;
      for (const double y : v) sum += y;
      mean.x.push_back(x), mean.y.push_back(sum / double(v.size()));
      lo.x.push_back(x), lo.y.push_back(*std::min_element(v.begin(), v.end()));
      hi.x.push_back(x), hi.y.push_back(*std::max_element(v.begin(), v.end()));
    }
    writeFileAtomically(dir / "aggregate.svg",
                        report::svgPlot({mean, lo, hi}, metric + " over the sweep (mean, min, max per " + by + ")", by, metric));
  }
  return rows.size();
}

}  // namespace pbpm::study
