#include "apps/pelletbpm/stages.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/atomic_file.h"

namespace fs = std::filesystem;

namespace pbpm::study {
namespace {
volatile sig_atomic_t gInterrupted = 0;
volatile pid_t gChild = 0;
void forwardSignal(int sig) {
  gInterrupted = 1;
  if (gChild > 0) kill(gChild, sig == SIGTERM ? SIGTERM : SIGINT);  // the program checkpoints and stops
}
}  // namespace

void forwardSignals() {
  std::signal(SIGINT, forwardSignal);
  std::signal(SIGTERM, forwardSignal);
}
bool stopRequested() { return gInterrupted != 0; }

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& a : v) {
    if (!s.empty()) s += ' ';
    s += a.find_first_of(" \t'\"") == std::string::npos ? a : "'" + a + "'";
  }
  return s;
}

void writeStageRecord(const fs::path& dir, const Stage& s, const std::string& state, const std::string& binDir) {
  const nlohmann::json j = {{"stage", s.name},   {"kind", s.kind},     {"state", state},
                            {"hash", s.hash},    {"output", s.output}, {"command", binDir + "/" + joined(s.argv)},
                            {"inputs", s.inputs}, {"settings", s.settings}};
  writeFileAtomically(dir / "stage.json", j.dump(2) + "\n");
}

std::pair<std::string, std::string> stageRecord(const fs::path& dir) {
  const nlohmann::json j = nlohmann::json::parse(readText(dir / "stage.json"), nullptr, false);
  if (j.is_discarded() || !j.is_object()) return {};
  return {j.value("state", std::string()), j.value("hash", std::string())};
}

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

}  // namespace pbpm::study
