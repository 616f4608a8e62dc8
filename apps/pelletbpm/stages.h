#pragma once
// pelletbpm's stages (docs/study.md): what a stage is, its record in the stage folder (stage.json:
// the command, the hash, the state), and running its program there with stdout/stderr to log.txt
// and SIGINT/SIGTERM passed on (the program checkpoints and stops).
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace pbpm::study {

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

std::string readText(const std::filesystem::path& p);
// The arguments as one shell-readable line (quoted where they hold blanks or quotes).
std::string joined(const std::vector<std::string>& v);

// stage.json of a stage in `state` (running, complete, interrupted, failed).
void writeStageRecord(const std::filesystem::path& dir, const Stage& s, const std::string& state, const std::string& binDir);
// {state, hash} of a stage folder's stage.json ({"", ""} if there is none or it is unreadable).
std::pair<std::string, std::string> stageRecord(const std::filesystem::path& dir);

// Installs the handlers that pass SIGINT/SIGTERM to the running program; stopRequested() is true
// once one came.
void forwardSignals();
bool stopRequested();
// Runs argv (argv[0] a program in binDir) in `dir`, stdout and stderr appended to dir/log.txt.
// Its exit code (128 + signal if it was killed).
int runIn(const std::filesystem::path& dir, const std::string& binDir, std::vector<std::string> argv);

}  // namespace pbpm::study
