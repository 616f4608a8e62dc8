#pragma once
// Shared helpers of the benchmark programs: wall clock, peak memory, machine description, and a
// tiny JSON writer (benchmarks print one JSON object on stdout; progress goes to stderr).
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <vector>
#include <cmath>
#include <sstream>
#include <string>
#include <thread>

namespace pbpm::bench {

inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Peak resident set size of this process so far, in MB.
inline double peakRssMB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

// Current resident set size in MB (from /proc/self/statm).
inline double currentRssMB() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// Resets the kernel's peak-RSS mark (VmHWM) so that the next peakSinceResetMB() measures one step.
inline void resetPeak() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
}
inline double peakSinceResetMB() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return peakRssMB();
}

inline std::string cpuModel() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

// Ordered JSON object of numbers and strings, printed flat or nested by key prefix "a.b".
class Json {
public:
  void num(const std::string& k, double v) {  // null where not finite (JSON has no inf or nan)
    std::ostringstream s;
    s.precision(6);
    s << v;
    items_.emplace_back(k, std::isfinite(v) ? s.str() : "null");
  }
  void str(const std::string& k, const std::string& v) { items_.emplace_back(k, "\"" + v + "\""); }
  void machine() {
    str("machine.cpu", cpuModel());
    num("machine.hardware_threads", std::thread::hardware_concurrency());
  }
  std::string dump() const {
    std::string out = "{\n";
    for (std::size_t i = 0; i < items_.size(); ++i)
      out += "  \"" + items_[i].first + "\": " + items_[i].second + (i + 1 < items_.size() ? ",\n" : "\n");
    return out + "}\n";
  }
  void print() const { std::fputs(dump().c_str(), stdout); }

private:
  std::vector<std::pair<std::string, std::string>> items_;
};

}  // namespace pbpm::bench
