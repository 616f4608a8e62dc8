// pelletbpm: one command from a CT volume (or the built-in phantom) to the reports. Reads a study
// file (docs/study.md; example data/studies/demo.toml) and runs the chain
//   ct2bpm phantom/mask -> ct2bpm build -> bpm-run (each [[run]] in order) -> porecompare
// with each stage's outputs, its command and its resolved inputs in a stage folder. A stage whose
// inputs and configuration are unchanged (content hash over the study's settings for it, the input
// files' SHA-256 and the hashes of the stages it reads) is skipped; a bpm-run stage that was
// interrupted (SIGINT: bpm-run writes its checkpoint) continues from its checkpoint
// (bpm-run --restart). --dry-run prints the plan.
#include <CLI/CLI.hpp>
#include <toml++/toml.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/report.h"
#include "apps/common/app_main.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/sha256.h"

namespace fs = std::filesystem;

namespace pbpm {
namespace {

volatile sig_atomic_t gInterrupted = 0;
volatile pid_t gChild = 0;
void forwardSignal(int sig) {
  gInterrupted = 1;
  if (gChild > 0) kill(gChild, sig == SIGTERM ? SIGTERM : SIGINT);  // the program checkpoints and stops
}

struct Stage {
  std::string name;                 // folder name: "01-mask", "03-run-devol", ...
  std::string kind;                 // mask, structure, run, compare
  std::vector<std::string> argv;    // program (bare name) and arguments; paths relative to the stage folder
  std::string settings;             // the study's settings for this stage, as text (hashed)
  std::vector<std::string> inputs;  // external input files (hashed by content)
  std::vector<std::size_t> after;   // stages it reads (their hashes are hashed)
  std::string hash;
  std::string output;               // the stage's main output file (relative to its folder)
  std::string sceneText;            // run stages: the scene as run (the file, or with a sweep's keys)
};

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// key = value pairs of a TOML table as command-line options --key value (nested tables as
// --table.key; arrays as space-separated values), in the table's order.
void tableOptions(const toml::table& t, const std::string& prefix, std::vector<std::string>& out,
                  const std::string& where) {
  for (const auto& [k, v] : t) {
    const std::string key = prefix + std::string(k.str());
    if (const toml::table* sub = v.as_table()) {
      tableOptions(*sub, key + ".", out, where);
      continue;
    }
    out.push_back("--" + key);
    const auto scalar = [&](const toml::node& n) -> std::string {
      if (n.is_string()) return *n.value<std::string>();
      if (n.is_integer()) return std::to_string(*n.value<std::int64_t>());
      if (n.is_floating_point()) {
        std::ostringstream o;
        o.precision(17);
        o << *n.value<double>();
        return o.str();
      }
      if (n.is_boolean()) return *n.value<bool>() ? "true" : "false";
      throw InputError(where + ": " + key + ": expected a string, number, boolean or array of them");
    };
    if (const toml::array* a = v.as_array()) {
      for (const toml::node& e : *a) out.push_back(scalar(e));
    } else {
      out.push_back(scalar(v));
    }
  }
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& a : v) {
    if (!s.empty()) s += ' ';
    s += a.find_first_of(" \t'\"") == std::string::npos ? a : "'" + a + "'";
  }
  return s;
}

// A tiny JSON of the stage record (no nesting beyond strings and one array).
std::string stageJson(const Stage& s, const std::string& state, const std::string& binDir) {
  const auto q = [](const std::string& x) {
    std::string o = "\"";
    for (const char c : x) {
      if (c == '"' || c == '\\') o += '\\';
      o += c;
    }
    return o + "\"";
  };
  std::ostringstream o;
  o << "{\n  \"stage\": " << q(s.name) << ",\n  \"kind\": " << q(s.kind) << ",\n  \"state\": " << q(state)
    << ",\n  \"hash\": " << q(s.hash) << ",\n  \"command\": " << q(binDir + "/" + joined(s.argv))
    << ",\n  \"output\": " << q(s.output) << ",\n  \"inputs\": [";
  for (std::size_t k = 0; k < s.inputs.size(); ++k) o << (k ? ", " : "") << q(s.inputs[k]);
  o << "],\n  \"settings\": " << q(s.settings) << "\n}\n";
  return o.str();
}

// "state" and "hash" of a stage folder's stage.json ("" if none).
std::pair<std::string, std::string> stageRecord(const fs::path& dir) {
  const std::string t = readText(dir / "stage.json");
  const auto field = [&](const std::string& k) {
    const auto at = t.find("\"" + k + "\": \"");
    if (at == std::string::npos) return std::string();
    const auto b = at + k.size() + 5, e = t.find('"', b);
    return e == std::string::npos ? std::string() : t.substr(b, e - b);
  };
  return {field("state"), field("hash")};
}

// Runs argv (argv[0] a program in binDir) in `dir`, stdout and stderr to dir/log.txt. Exit code.
int runIn(const fs::path& dir, const std::string& binDir, std::vector<std::string> argv) {
  argv[0] = binDir + "/" + argv[0];
  std::vector<char*> a;
  for (std::string& s : argv) a.push_back(s.data());
  a.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    if (chdir(dir.c_str()) != 0) _exit(127);
    FILE* log = std::fopen("log.txt", "a");
    if (!log) _exit(127);
    dup2(fileno(log), 1);
    dup2(fileno(log), 2);
    execv(a[0], a.data());
    _exit(127);
  }
  gChild = pid;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  gChild = 0;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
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
    AtomicOutput out(dir / "aggregate.csv");
    {
      std::ofstream f(out.tmp());
      for (std::size_t c = 0; c < columns.size(); ++c) f << (c ? "," : "") << columns[c];
      f << "\n";
      for (const auto& r : rows) {
        for (std::size_t c = 0; c < columns.size(); ++c) f << (c ? "," : "") << (r.count(columns[c]) ? r.at(columns[c]) : "");
        f << "\n";
      }
      if (!f) throw InputError((dir / "aggregate.csv").string() + ": could not write");
    }
    out.commit();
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
    AtomicOutput out(dir / "aggregate.svg");
    {
      std::ofstream f(out.tmp());
      f << report::svgPlot({mean, lo, hi}, metric + " over the sweep (mean, min, max per " + by + ")", by, metric);
    }
    out.commit();
  }
  return rows.size();
}

}  // namespace
}  // namespace pbpm

int main(int argc, char** argv) {
  using namespace pbpm;
  CLI::App cli{"pelletbpm: run a study (CT or phantom -> structure -> bpm-run scenes -> porecompare) stage by stage"};
  cli.option_defaults()->always_capture_default();
  std::string study, out, binDir;
  bool dryRun = false, quiet = false;
  std::string sweep;
  long taskId = -1;
  std::string aggregateDir, metric, by;
  cli.add_option("study", study, "study file (TOML; docs/study.md)");
  cli.add_option("--aggregate", aggregateDir, "collect a sweep's tasks (the folder with task-*/) into aggregate.csv; runs nothing");
  cli.add_option("--metric", metric, "with --aggregate: a column to plot (aggregate.svg), e.g. devol.mass_ratio");
  cli.add_option("--by", by, "with --aggregate: the column it is plotted against, e.g. run.devol.thermal.bed_temperature");
  cli.add_option("--out", out, "output folder (default: the study's out, else out/<name>)");
  cli.add_option("--bin-dir", binDir, "folder of ct2bpm, bpm-run and porecompare (default: this program's)");
  cli.add_flag("--dry-run", dryRun, "print the stages, their state (up to date / to run / to resume) and commands; run nothing");
  cli.add_flag("-q,--quiet", quiet, "only errors");
  cli.add_option("--sweep", sweep,
                 "CSV table: a header of dotted keys (structure.seed, input.threshold, run.<name>.<scene key>) and one "
                 "row per task; the task's row overrides the study, its outputs go to <out>/task-<hash of the resolved study>");
  cli.add_option("--task-id", taskId, "with --sweep: the row (0 = the first data row; default $SLURM_ARRAY_TASK_ID)");
  int rc = kExitOk;
  if (!app::parseCommandLine(cli, argc, argv, rc)) return rc;
  return app::runProgram("pelletbpm", [&]() -> int {
    std::signal(SIGINT, forwardSignal);
    std::signal(SIGTERM, forwardSignal);
    if (!aggregateDir.empty()) {
      const std::size_t n = aggregate(aggregateDir, metric, by);
      if (!quiet) std::printf("pelletbpm: %zu tasks -> %s/aggregate.csv\n", n, aggregateDir.c_str());
      return kExitOk;
    }
    if (study.empty()) throw InputError("a study file is required (or --aggregate DIR)");
    if (!fs::is_regular_file(study)) throw InputError("study file '" + study + "' does not exist or is not a file");
    toml::table t;
    try {
      t = toml::parse_file(study);
    } catch (const toml::parse_error& e) {
      throw InputError(study + ": not a valid TOML file: " + std::string(e.description()) + " (line " +
                       std::to_string(e.source().begin.line) + ")");
    }
    const fs::path base = fs::absolute(study).parent_path();
    const auto path = [&](const std::string& p) { return fs::path(p).is_absolute() ? fs::path(p) : base / p; };
    const std::string name = t["name"].value_or(std::string("study"));
    if (out.empty()) out = t["out"].value_or(std::string("out/" + name));
    if (binDir.empty()) binDir = fs::canonical("/proc/self/exe").parent_path().string();
    for (const char* p : {"ct2bpm", "bpm-run", "porecompare"})
      if (!fs::exists(fs::path(binDir) / p))
        throw InputError("--bin-dir '" + binDir + "': no " + p + " there; expected the folder of the built programs");
    for (const auto& [k, v] : t)
      if (k != "name" && k != "out" && k != "format_version" && k != "input" && k != "structure" && k != "run" &&
          k != "compare")
        throw InputError(study + ": unknown key '" + std::string(k.str()) +
                         "'; expected name, out, [input], [structure], [[run]], [compare]");
    // A sweep task: its row of the table overrides keys of the study (and of its runs' scenes).
    std::map<std::string, std::vector<std::pair<std::string, std::string>>> sceneOverrides;  // run -> (key, value)
    std::string taskJson;
    fs::path root = fs::absolute(out);
    if (!sweep.empty()) {
      if (taskId < 0) {
        const char* env = std::getenv("SLURM_ARRAY_TASK_ID");
        if (!env) throw InputError("--sweep " + sweep + ": expected --task-id N (or $SLURM_ARRAY_TASK_ID)");
        taskId = std::strtol(env, nullptr, 10);
      }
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
      std::ostringstream tj, canon;
      tj << "{\n  \"task_id\": " << taskId << ",\n  \"sweep\": \"" << fs::absolute(sweep).string() << "\",\n  \"values\": {";
      for (std::size_t c = 0; c < head.size(); ++c) {
        const std::string& key = head[c];
        if (key.rfind("run.", 0) == 0) {
          const auto dot = key.find('.', 4);
          if (dot == std::string::npos) throw InputError(sweep + ": column '" + key + "': expected run.<name>.<scene key>");
          sceneOverrides[key.substr(4, dot - 4)].push_back({key.substr(dot + 1), row[c]});
        } else if (key == "name" || key == "out") {
          throw InputError(sweep + ": column '" + key + "': the name and out of a sweep are the study's");
        } else {
          setValue(t, key, row[c], sweep);
        }
        tj << (c ? ", " : "") << "\"" << key << "\": \"" << row[c] << "\"";
        canon << key << "=" << row[c] << "\n";
      }
      tj << "}\n}\n";
      taskJson = tj.str();
      std::ostringstream st;
      st << t;  // the resolved study
      const std::string text = st.str() + "\n" + canon.str();
      root /= "task-" + sha256Hex(text.data(), text.size()).substr(0, 12);
    }
    std::vector<Stage> stages;

    // 1. The solid mask: from the phantom or the user's CT.
    {
      Stage s;
      s.name = "01-mask", s.kind = "mask", s.output = "mask.vdb";
      const toml::table* in = t["input"].as_table();
      std::vector<std::string> opts;
      std::string ct, phantom = "full";
      if (in) {
        for (const auto& [k, v] : *in) {
          const std::string key(k.str());
          if (key == "ct") ct = v.value_or(std::string());
          else if (key == "phantom") phantom = v.value_or(std::string());
          else {
            toml::table one;
            one.insert(k, v);
            tableOptions(one, "", opts, study + ": [input]");
          }
        }
      }
      if (!ct.empty()) {
        const fs::path p = path(ct);
        if (!fs::exists(p)) throw InputError(study + ": [input] ct = '" + ct + "' does not exist");
        s.argv = {"ct2bpm", "--force", "-q", "mask", "--ct", p.string(), "--out", "mask.vdb", "--json", "mask.json"};
        if (fs::is_regular_file(p)) s.inputs.push_back(p.string());
      } else {
        if (phantom != "full" && phantom != "sample")
          throw InputError(study + ": [input] phantom = '" + phantom + "'; expected \"full\" or \"sample\" (or ct = \"file\")");
        s.argv = {"ct2bpm", "--force", "-q", "mask", "--out", "mask.vdb", "--json", "mask.json"};
        if (phantom == "sample") s.argv.push_back("--sample");
      }
      s.argv.insert(s.argv.end(), opts.begin(), opts.end());
      s.settings = joined(s.argv);
      stages.push_back(s);
    }
    // 2. The structure.
    {
      Stage s;
      s.name = "02-structure", s.kind = "structure", s.output = "structure.h5", s.after = {0};
      s.argv = {"ct2bpm", "--force", "-q", "build", "--mask", "../01-mask/mask.vdb", "--out", "structure.h5", "--json",
                "structure.json"};
      if (const toml::table* st = t["structure"].as_table()) {
        toml::table rest;
        for (const auto& [k, v] : *st) {
          if (k == "config") {
            const fs::path p = path(v.value_or(std::string()));
            if (!fs::is_regular_file(p)) throw InputError(study + ": [structure] config = '" + p.string() + "' does not exist");
            s.argv.insert(s.argv.end(), {"--config", p.string()});
            s.inputs.push_back(p.string());
          } else {
            rest.insert(k, v);
          }
        }
        tableOptions(rest, "", s.argv, study + ": [structure]");
      }
      s.settings = joined(s.argv);
      stages.push_back(s);
    }
    // 3. The runs, in order; each reads the structure or an earlier run's snapshot.
    std::map<std::string, std::size_t> runStage;
    std::vector<std::string> runOrder;
    const auto number = [](std::size_t k) {
      char b[8];
      std::snprintf(b, sizeof b, "%02zu", k + 1);
      return std::string(b);
    };
    if (const toml::array* runs = t["run"].as_array()) {
      int k = 0;
      for (const toml::node& n : *runs) {
        const toml::table* r = n.as_table();
        const std::string where = study + ": run[" + std::to_string(k++) + "]";
        if (!r) throw InputError(where + ": expected a table");
        for (const auto& [k, v] : *r)
          if (k != "name" && k != "scene" && k != "from" && k != "options")
            throw InputError(where + ": unknown key '" + std::string(k.str()) + "'; expected name, scene, from, options");
        const std::string rn = (*r)["name"].value_or(std::string()), scene = (*r)["scene"].value_or(std::string()),
                          from = (*r)["from"].value_or(std::string("structure"));
        if (rn.empty() || rn.find_first_of("/ ") != std::string::npos || runStage.count(rn))
          throw InputError(where + ": name = '" + rn + "'; expected a unique name without spaces or slashes");
        const fs::path sp = path(scene);
        if (!fs::is_regular_file(sp)) throw InputError(where + ": scene = '" + scene + "' does not exist");
        Stage s;
        s.name = number(stages.size()) + "-run-" + rn, s.kind = "run", s.output = "results.h5";
        std::string structure;
        if (from == "structure") {
          structure = "../02-structure/structure.h5", s.after = {1};
        } else {
          const auto colon = from.rfind(':');
          const std::string src = from.substr(0, colon), snap = colon == std::string::npos ? "last" : from.substr(colon + 1);
          if (!runStage.count(src))
            throw InputError(where + ": from = '" + from + "'; expected \"structure\" or an earlier run's \"name:last\"");
          s.after = {runStage[src]};
          structure = "../" + stages[runStage[src]].name + "/results.h5:" + snap;
        }
        s.inputs.push_back(sp.string());
        s.sceneText = readText(sp);
        if (sceneOverrides.count(rn)) {  // the sweep's scene keys, written into the stage's scene.toml
          toml::table sc;
          try {
            sc = toml::parse(s.sceneText, sp.string());
          } catch (const toml::parse_error& e) {
            throw InputError(sp.string() + ": not a valid TOML file: " + std::string(e.description()));
          }
          for (const auto& [key, value] : sceneOverrides[rn]) setValue(sc, key, value, sweep);
          std::ostringstream o;
          o << sc << "\n";
          s.sceneText = o.str();
          s.inputs.clear();  // hashed as the resolved text below
          sceneOverrides.erase(rn);
        }
        s.argv = {"bpm-run", "--force", "-q", "--scene", "scene.toml", "--structure", structure, "--out", "results.h5"};
        std::vector<std::string> extra;
        if (const toml::table* o = (*r)["options"].as_table()) tableOptions(*o, "", extra, where + ".options");
        s.argv.insert(s.argv.end(), extra.begin(), extra.end());
        s.settings = joined(s.argv) + "\nscene " + sp.string() + "\n" + s.sceneText;
        runStage[rn] = stages.size();
        runOrder.push_back(rn);
        stages.push_back(s);
      }
    }
    if (!sceneOverrides.empty())
      throw InputError(sweep + ": column run." + sceneOverrides.begin()->first + ".*: the study has no run of that name");
    // 4. The comparisons: porecompare of runs' results (default every run) against the mask.
    {
      std::vector<std::string> which;
      if (const toml::table* c = t["compare"].as_table()) {
        for (const auto& [k, v] : *c)
          if (k != "runs") throw InputError(study + ": [compare] unknown key '" + std::string(k.str()) + "'; expected runs");
        if (const toml::array* a = (*c)["runs"].as_array())
          for (const toml::node& n : *a) which.push_back(n.value_or(std::string()));
      } else {
        which = runOrder;
      }
      for (const std::string& rn : which) {
        if (!runStage.count(rn)) throw InputError(study + ": [compare] runs names '" + rn + "', which is no [[run]]");
        Stage s;
        s.name = number(stages.size()) + "-compare-" + rn, s.kind = "compare", s.output = "report.html", s.after = {0, runStage[rn]};
        s.argv = {"porecompare", "--force", "-q", "--mask", "../01-mask/mask.vdb", "--results",
                  "../" + stages[runStage[rn]].name + "/results.h5", "--out", "."};
        s.settings = joined(s.argv);
        stages.push_back(s);
      }
    }
    // Hashes: settings, input contents, and the hashes of the stages read.
    for (Stage& s : stages) {
      std::string h = "pelletbpm stage 1\n" + s.settings + "\n";
      for (const std::string& f : s.inputs) h += f + " " + sha256File(f) + "\n";
      for (const std::size_t a : s.after) h += stages[a].name + " " + stages[a].hash + "\n";
      s.hash = sha256Hex(h.data(), h.size());
    }
    if (!taskJson.empty() && !dryRun) {
      fs::create_directories(root);
      std::ofstream f(root / "task.json");
      f << taskJson;
    }
    // Plan and run.
    for (Stage& s : stages) {
      const fs::path dir = root / s.name;
      const auto [state, hash] = stageRecord(dir);
      const bool fresh = hash == s.hash && state == "complete" && fs::exists(dir / s.output);
      const bool resume = s.kind == "run" && hash == s.hash && state == "interrupted" && fs::exists(dir / "results.h5");
      const char* what = fresh ? "up to date" : resume ? "to resume" : "to run";
      if (dryRun) {
        std::printf("%-28s %-10s %s\n", s.name.c_str(), what, joined(s.argv).c_str());
        continue;
      }
      if (fresh) {
        if (!quiet) std::printf("pelletbpm: %-28s up to date\n", s.name.c_str());
        continue;
      }
      fs::create_directories(dir);
      if (s.kind == "run") {
        std::ofstream f(dir / "scene.toml", std::ios::binary);
        f << s.sceneText;
      }
      std::vector<std::string> cmd = s.argv;
      if (resume)  // from the checkpoint (its stored scene) into a new file, which then takes the old one's place
        cmd = {"bpm-run", "--force", "-q", "--restart", "results.h5", "--out", "continued.h5"};
      {
        std::ofstream f(dir / "stage.json");
        f << stageJson(s, "running", binDir);
      }
      if (!quiet) std::printf("pelletbpm: %-28s %s ...\n", s.name.c_str(), resume ? "resuming" : "running");
      std::fflush(stdout);
      const int code = runIn(dir, binDir, cmd);
      std::string log = readText(dir / "log.txt");
      const bool interrupted = gInterrupted || log.find("stopped (interrupted)") != std::string::npos;
      if (code == 0 && resume) {  // the continued file holds the whole history so far
        for (const char* ext : {".h5", ".xdmf", ".history.csv"})
          if (fs::exists(dir / (std::string("continued") + ext)))
            fs::rename(dir / (std::string("continued") + ext), dir / (std::string("results") + ext));
      }
      {
        std::ofstream f(dir / "stage.json");
        f << stageJson(s, code != 0 ? "failed" : (interrupted && s.kind == "run") ? "interrupted" : "complete", binDir);
      }
      if (code != 0) {
        std::fprintf(stderr, "pelletbpm: stage %s failed (exit %d); its log: %s\n", s.name.c_str(), code,
                     (dir / "log.txt").c_str());
        return code == kExitBadInput ? kExitBadInput : kExitInternal;
      }
      if (interrupted) {
        std::fprintf(stderr, "pelletbpm: interrupted in %s; run the same command again to continue from its checkpoint\n",
                     s.name.c_str());
        return kExitOk;
      }
    }
    if (!dryRun && !quiet) std::printf("pelletbpm: done; results in %s\n", root.c_str());
    return kExitOk;
  });
}
