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

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "apps/common/app_main.h"
#include "apps/pelletbpm/stages.h"
#include "apps/pelletbpm/sweep.h"
#include "common/error.h"
#include "common/sha256.h"

namespace fs = std::filesystem;

namespace pbpm {
namespace {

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

}  // namespace
}  // namespace pbpm

int main(int argc, char** argv) {
  using namespace pbpm;
  using namespace pbpm::study;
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
    forwardSignals();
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
      SweepTask task = applySweepRow(t, sweep, taskId);
      sceneOverrides = std::move(task.sceneOverrides);
      taskJson = std::move(task.taskJson);
      root /= task.folder;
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
      writeFileAtomically(root / "task.json", taskJson);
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
      if (s.kind == "run") writeFileAtomically(dir / "scene.toml", s.sceneText);
      std::vector<std::string> cmd = s.argv;
      if (resume)  // from the checkpoint (its stored scene) into a new file, which then takes the old one's place
        cmd = {"bpm-run", "--force", "-q", "--restart", "results.h5", "--out", "continued.h5"};
      writeStageRecord(dir, s, "running", binDir);
      if (!quiet) std::printf("pelletbpm: %-28s %s ...\n", s.name.c_str(), resume ? "resuming" : "running");
      std::fflush(stdout);
      const int code = runIn(dir, binDir, cmd);
      std::string log = readText(dir / "log.txt");
      const bool interrupted = stopRequested() || log.find("stopped (interrupted)") != std::string::npos;
      if (code == 0 && resume) {  // the continued file holds the whole history so far
        for (const char* ext : {".h5", ".xdmf", ".history.csv"})
          if (fs::exists(dir / (std::string("continued") + ext)))
            fs::rename(dir / (std::string("continued") + ext), dir / (std::string("results") + ext));
      }
      writeStageRecord(dir, s, code != 0 ? "failed" : (interrupted && s.kind == "run") ? "interrupted" : "complete", binDir);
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
