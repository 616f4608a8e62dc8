#pragma once
// User + system CPU seconds of this process so far (all threads). Next to the wall time it shows
// how much of the machine a step got: on the shared 2-core development machine the wall time also
// measures the neighbours, CPU time / threads is what the step takes on idle cores.
#include <sys/resource.h>

namespace pbpm {

inline double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

}  // namespace pbpm
