#pragma once
// Memory estimates before allocating (issue 11: a header or a parameter that asks for more memory
// than the machine has is bad input, exit 2 with the estimate, not a crash or a swap storm).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "common/error.h"

namespace pbpm {

// The machine's physical memory in bytes (UINTMAX_MAX if unknown).
inline std::uintmax_t physicalMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? std::uintmax_t(pages) * std::uintmax_t(page) : UINTMAX_MAX;
}

// Whether `bytes` (an estimate, in double: products of lying dimensions overflow 64 bits) fits in
// 75 % of the physical memory.
inline bool fitsInMemory(double bytes) { return !(bytes > 0.75 * double(physicalMemoryBytes())); }

// Throws InputError "<what> need X GB; this machine has Y GB ..." unless fitsInMemory(bytes).
inline void requireFitsInMemory(double bytes, const std::string& what) {
  if (fitsInMemory(bytes)) return;
  const double have = double(physicalMemoryBytes());
  char b[160];
  std::snprintf(b, sizeof b, " need %.3g GB; this machine has %.3g GB of memory (expected at most 75 %% of it)",
                bytes / 1e9, have / 1e9);
  throw InputError(what + b);
}

}  // namespace pbpm
