#pragma once
// Bit-for-bit equality of two arrays (restart and CPU/GPU tests: no tolerance).
#include <cstring>
#include <vector>

namespace pbpm::test {

template <class V>
bool sameBytes(const std::vector<V>& a, const std::vector<V>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(V)) == 0);
}

}  // namespace pbpm::test
