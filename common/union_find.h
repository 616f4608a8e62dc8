#pragma once
// Disjoint sets over 0..n-1 (path halving, union by size): the fragments of the intact-bond graph
// (analysis/fragments.h) and the spatial clusters of the in-run surface detection
// (coupling/imaging_area_provider.cpp). Header-only, no dependencies.
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

namespace pbpm {

class UnionFind {
public:
  explicit UnionFind(std::size_t n) : parent_(n), size_(n, 1) { std::iota(parent_.begin(), parent_.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  // Joins the sets of a and b; false if they were one already.
  bool join(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a == b) return false;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
    return true;
  }

private:
  std::vector<std::uint32_t> parent_, size_;
};

}  // namespace pbpm
