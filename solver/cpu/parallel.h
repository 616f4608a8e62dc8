#pragma once
// The two TBB loop shapes of the CPU passes (mechanics and transport): a parallel for and a
// deterministic reduction. Fixed grain: with parallel_deterministic_reduce the split tree (and so
// the summation order) depends only on the range and the grain, never on the number of threads.
#include <cstddef>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

namespace pbpm::cpu {

using Range = tbb::blocked_range<std::size_t>;
inline constexpr std::size_t kGrain = 1024;

template <class F>
void parallelFor(std::size_t n, F&& f) {
  tbb::parallel_for(Range(0, n, kGrain), [&](const Range& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) f(k);
  });
}

// sum over k of body(k, acc) into Acc (Acc{} the zero, += the combination).
template <class Acc, class F>
Acc deterministicSum(std::size_t n, F&& body) {
  return tbb::parallel_deterministic_reduce(
      Range(0, n, kGrain), Acc{},
      [&](const Range& r, Acc acc) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) body(k, acc);
        return acc;
      },
      [](Acc a, const Acc& b) { return a += b; });
}

}  // namespace pbpm::cpu
