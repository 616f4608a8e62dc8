#pragma once
// Step 5 of Sect. 2.2.2: adjust the bond diameters until the mean flux measure of imaging/flux.h
// over the solid, non-particle voxels inside the pellet is about one per axis:
//   F_a = sum_b u_a(b)^2 n_b / |region \ particles|,
// region = CT solid voxels inside the hull, n_b = voxels of bond b (Eqs. 7-11) in the region and
// outside every particle.
//
// Decisions:
//  - Radius law. Bond b gets r_b = min(r0_b * s(u_b), R_b): r0_b its initial radius (step 3),
//    R_b its trimmed radius (step 4), s(u) a factor that depends only on the bond's direction.
//    Bonds in pore-free solid are not capped, so they all end with the same radius per direction
//    (the paper's "chosen bond diameter"); bonds near pores keep the narrower trimmed radius.
//    Growing a bond beyond R_b would push it back into the pores that step 4 removed it from, so
//    R_b is a hard cap; since R_b <= r0_b, no bond ends wider than its initial radius either.
//    The factors themselves may exceed 1: that lets oblique bonds grow to their caps when an
//    axis needs more flux (lowering lambda_x also lowers F_z through bonds between x and z).
//  - Mode PerAxis (default): s(u) = sum_a lambda_a u_a^2, three factors solved so that each F_a is
//    1 (a bond along x is scaled by lambda_x, one at 45 deg in xy by the mean of lambda_x and
//    lambda_y). One global factor cannot make three different F_a all 1; the paper asks for
//    "approximately one for each direction", and the anisotropy is real: pores between pressed
//    chips are flat sheets normal to z, so trimming removes more z-bonds. Mode Global: one factor
//    lambda, chosen so that the mean of the three F_a is 1; the anisotropy is reported.
//  - Iteration: exact flux evaluations (the counts of imaging/flux.h bondVoxelCounts;
//    bonds whose radius did not change keep their counts) and a secant step on log F_a against
//    log lambda_a per axis (the diagonal of the Jacobian: F_a is dominated by the bonds along a);
//    it stops when every |F_a - 1| <= tolerance (Global: |mean - 1|).
//  - If the flux stays below 1 even with every bond at its cap, no admissible radius reaches it:
//    the result says so (converged = false) and keeps the caps.
#include <array>
#include <cstdint>
#include <vector>

#include "imaging/bitmask.h"
#include "imaging/structure_view.h"

namespace pbpm {

class Progress;

struct NormalizeParams {
  enum class Mode { PerAxis, Global, Off };
  Mode mode = Mode::PerAxis;
  double tolerance = 0.01;  // |F_a - 1| accepted (the issue asks for 2 %)
  int maxIterations = 12;   // flux evaluations after the first
};

void validate(const NormalizeParams& p);

struct NormalizeResult {
  std::array<double, 3> fluxBefore{0, 0, 0};  // with the trimmed radii
  std::array<double, 3> fluxAfter{0, 0, 0};
  std::array<double, 3> lambda{1, 1, 1};      // s(u) = sum_a lambda_a u_a^2
  std::vector<double> radius;                 // per bond, m
  std::size_t regionVoxels = 0;               // |region \ particles|
  std::size_t capped = 0;                     // bonds at their trimmed radius
  int evaluations = 0;
  bool converged = false;
  double seconds = 0;
};

// bonds.radius: the trimmed radii R_b (caps); initialRadius: r0_b per bond. region and
// particleMask share one grid (the CT lattice).
NormalizeResult normalizeFlux(ParticlesView particles, BondsView bonds, const std::vector<double>& initialRadius,
                              const BitMask& region, const BitMask& particleMask, const NormalizeParams& p,
                              Progress* progress = nullptr);

}  // namespace pbpm
