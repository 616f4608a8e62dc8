#pragma once
// The effective conductivity of a bond network, measured independently of the voxel flux measure
// of Sect. 2.2.2 step 5: every bond a conductor k A_b / L_b (Eq. 18 with one k), a box cut out of
// the structure (particles with their centre inside it, bonds between them), an affine temperature
// T = 1 - (x_a - lo_a)/(hi_a - lo_a) imposed on every particle within `layer` of any face of the
// box (a uniform gradient on the whole boundary, as for a representative volume), the interior
// solved (sum_b G_b (T_j - T_i) = 0, preconditioned conjugate gradients). Then
//   k_eff / k = Q / (A |dT/dx|),
// Q the heat through cross-sections normal to the axis in the middle of the box: the bonds whose
// segment crosses the plane inside a lateral patch of area A that keeps layer + 2 r_max off the
// box's faces (the patch edge cuts bonds at random, so the count is unbiased), averaged over five
// planes; dT/dx the least-squares slope of the solved interior. A first version cut the box with
// insulated sides and used its cross-section: bonds missing across the cut sides biased it low by
// ~10 % for a 3.6 mm box (and more for smaller ones); this estimator does not depend on the box size
// beyond its sampling noise.
//
// conductanceNormalize() offers what the voxel flux normalization only approximates: bond radii
// scaled so that the network's k_eff / k is 1 per axis (a bond of direction n has its area
// multiplied by sum_a n_a^2 / ratio_a, iterated).
#include <array>
#include <cstddef>
#include <string>

#include "structure/structure.h"

namespace pbpm {

struct ConductivityBox {
  std::array<double, 3> lo{0, 0, 0}, hi{0, 0, 0};  // m; lo >= hi in any axis: the centres' bounding box
  double layer = 0;                                 // m; 0: 1.5 mean particle diameters
};

struct AxisConductivity {
  double ratio = 0;           // k_eff / k
  double flux = 0;            // W per (W/(m K)) and K: Q / (k dT)
  double slope = 0;           // dT/dx, 1/m
  double area = 0;            // A_eff, m^2
  std::size_t particles = 0, bonds = 0, fixed = 0;
  int iterations = 0;
  double residual = 0;        // relative, of the CG solve
};

struct NetworkConductivity {
  std::array<AxisConductivity, 3> axis;
  ConductivityBox box;        // the box used
  std::string describe() const;
};

// Throws InputError when the box holds too few particles or no path between the layers.
NetworkConductivity networkConductivity(const Structure& s, const ConductivityBox& box = {});

// The largest box that fits the cylinder hull of the centres (axis z): a square of side
// sqrt(2) (R - margin) and the full length minus margin, centred on the centroid.
ConductivityBox innerBox(const Structure& s, double margin);

struct ConductanceNormalization {
  std::array<double, 3> before{0, 0, 0}, after{0, 0, 0};  // k_eff / k per axis
  int iterations = 0;
};
// Scales s.bondRadius in place until |k_eff/k - 1| <= tolerance per axis (at most maxIterations).
ConductanceNormalization conductanceNormalize(Structure& s, const ConductivityBox& box, double tolerance = 0.01,
                                              int maxIterations = 6);

}  // namespace pbpm
