#pragma once
// Fragments of a bonded-particle structure (Sect. 3.4): the connected components of the graph whose
// nodes are the active particles and whose edges are the intact bonds (union-find with path halving
// and union by size). A particle joined by no intact bond is a fragment of its own. Components are
// numbered 0, 1, ... in the order of their smallest particle index, so the labels do not depend on
// the bond order; inactive (removed) particles get kNoFragment.
// Header-only (common/union_find.h): bpm-run writes the labels and the history columns, porecompare
// reads them back (analysis/ is the library of the third program; DESIGN.md layout).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

#include "common/union_find.h"

namespace pbpm {

constexpr std::uint32_t kNoFragment = 0xffffffffu;

struct Fragments {
  std::vector<std::uint32_t> id;      // per particle: its fragment, or kNoFragment
  std::vector<std::uint32_t> size;    // per fragment: particles
  std::vector<double> mass;           // per fragment: sum of the given masses (empty without masses)
  std::uint32_t count() const { return static_cast<std::uint32_t>(size.size()); }
  std::uint32_t singles() const {
    return static_cast<std::uint32_t>(std::count(size.begin(), size.end(), 1u));
  }
  // The largest fragment's share of the total mass (of the particles' count without masses); 0 if none.
  double largestFraction() const {
    if (size.empty()) return 0.0;
    if (mass.empty()) {
      const double total = std::accumulate(size.begin(), size.end(), 0.0);
      return double(*std::max_element(size.begin(), size.end())) / total;
    }
    const double total = std::accumulate(mass.begin(), mass.end(), 0.0);
    return total > 0 ? *std::max_element(mass.begin(), mass.end()) / total : 0.0;
  }
};

// pairs[b].i / .j: the particles of bond b; joined(b): whether bond b is intact; active(k): whether
// particle k exists; mass: per particle (nullptr: by count).
template <class Pair, class Joined, class Active>
Fragments findFragments(std::size_t n, const std::vector<Pair>& pairs, Joined joined, Active active,
                        const double* mass = nullptr) {
  UnionFind sets(n);
  for (std::size_t b = 0; b < pairs.size(); ++b) {
    const std::uint32_t i = pairs[b].i, j = pairs[b].j;
    if (joined(b) && active(i) && active(j)) sets.join(i, j);
  }
  Fragments f;
  f.id.assign(n, kNoFragment);
  std::vector<std::uint32_t> label(n, kNoFragment);  // root -> fragment
  for (std::size_t k = 0; k < n; ++k) {
    if (!active(k)) continue;
    const std::uint32_t r = sets.find(static_cast<std::uint32_t>(k));
    if (label[r] == kNoFragment) {
      label[r] = f.count();
      f.size.push_back(0);
      if (mass) f.mass.push_back(0.0);
    }
    const std::uint32_t id = f.id[k] = label[r];
    ++f.size[id];
    if (mass) f.mass[id] += mass[k];
  }
  return f;
}

}  // namespace pbpm
