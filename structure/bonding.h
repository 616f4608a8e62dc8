#pragma once
// Step 3 of Sect. 2.2.2: "between every pair of primary particles where the particles are less
// than 130 um apart from each other, a bond is generated". "Apart" is the surface gap
// |x_i - x_j| - r_i - r_j (negative for overlapping particles, which are bonded too), and "less
// than" is strict. Rest length = centre distance at creation (DESIGN.md: bonds are force-free
// when created). The initial bond radius is initialRadiusFactor times the smaller of the two
// particle radii; steps 4 and 5 (trimming, flux normalization) then set the final radius.
// Default factor 1: the largest bond whose Eqs. 7-11 cylinder stays inside the two spheres'
// bounding box, so that trimming starts from the widest bond and only ever narrows it.
#include <cstdint>
#include <vector>

#include "imaging/structure_view.h"

namespace pbpm {

struct BondingParams {
  double maxGap = 130e-6;             // m (paper)
  double initialRadiusFactor = 1.0;   // initial r_bond / min(r_i, r_j)
  // > 0: ignore maxGap and choose the gap that gives this many bonds per particle (the paper's
  // "about 10 : 1"): the (ratio x N)-th smallest surface gap among the pairs closer than
  // 2 r_max, bonds with gaps below it (strict, as for maxGap). The chosen gap is reported.
  double targetRatio = 0.0;
};

void validate(const BondingParams& p);

struct BondList {
  std::vector<std::int64_t> pair;  // M x 2, i < j, sorted by (i, j)
  std::vector<double> length0;     // M, m: centre distance
  std::vector<double> radius;      // M, m: initial radius
  double maxGap = 0;               // m: the gap used (BondingParams::maxGap, or the one targetRatio found)
};

// Cell-grid search (cells of 2 r_max + maxGap); parallel, output independent of threads.
BondList findBonds(ParticlesView particles, const BondingParams& p);

}  // namespace pbpm
