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

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "apps/common/app_main.h"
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

}  // namespace
}  // namespace pbpm

int main(int argc, char** argv) {
  using namespace pbpm;
  CLI::App cli{"pelletbpm: run a study (CT or phantom -> structure -> bpm-run scenes -> porecompare) stage by stage"};
  cli.option_defaults()->always_capture_default();
  std::string study, out, binDir;
  bool dryRun = false, quiet = false;
  cli.add_option("study", study, "study file (TOML; docs/study.md)")->required();
  cli.add_option("--out", out, "output folder (default: the study's out, else out/<name>)");
  cli.add_option("--bin-dir", binDir, "folder of ct2bpm, bpm-run and porecompare (default: this program's)");
  cli.add_flag("--dry-run", dryRun, "print the stages, their state (up to date / to run / to resume) and commands; run nothing");
  cli.add_flag("-q,--quiet", quiet, "only errors");
  int rc = kExitOk;
  if (!app::parseCommandLine(cli, argc, argv, rc)) return rc;
  return app::runProgram("pelletbpm", [&]() -> int {
    std::signal(SIGINT, forwardSignal);
    std::signal(SIGTERM, forwardSignal);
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
    const fs::path root = fs::absolute(out);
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
        s.argv = {"bpm-run", "--force", "-q", "--scene", "scene.toml", "--structure", structure, "--out", "results.h5"};
        std::vector<std::string> extra;
        if (const toml::table* o = (*r)["options"].as_table()) tableOptions(*o, "", extra, where + ".options");
        s.argv.insert(s.argv.end(), extra.begin(), extra.end());
        s.settings = joined(s.argv) + "\nscene " + sp.string();
        runStage[rn] = stages.size();
        runOrder.push_back(rn);
        stages.push_back(s);
      }
    }
    // 4. The comparisons: porecompare of runs' results (default every run) against the mask.
    {
      std::vector<std::string> which;
      if (const toml::table* c = t["compare"].as_table()) {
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
      if (s.kind == "run") fs::copy_file(s.inputs[0], dir / "scene.toml", fs::copy_options::overwrite_existing);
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
