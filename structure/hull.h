#pragma once
// The pellet hull of step 1 (Sect. 2.2.2): the closed outer surface that the primary particles
// fill. The paper approximates the pellet's surface by "a simplified triangulated surface"; here
// the hull is a signed distance function (positive inside, m), which gives the packing both the
// inside test and the direction in which the wall pushes a particle.
//
// Two sources:
//  - a cylinder (axis z) of given diameter, length and centre: the distance is analytic;
//  - a CT solid mask: the mask is reduced to a coarse grid (majority of cellFactor^3 voxels), closed
//    with a ball of closingDiameter (dilation, flood fill of the outside from the padded domain
//    boundary, erosion: the closed object of the surface detection of Sect. 2.5.2 with a large
//    probe), and the signed Euclidean distance to that object's boundary is tabulated on the coarse
//    grid and interpolated trilinearly. Interior pores, and surface pores narrower than the
//    closing ball, belong to the hull: they are removed later by pore carving (step 2), which
//    uses the full-resolution mask. The coarse grid is what makes the surface "simplified"; its
//    error is about half a cell (12 um for the defaults at 12 um voxels).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "common/huge_pages.h"
#include "imaging/bitmask.h"
#include "imaging/volume.h"

namespace pbpm {

class Progress;

struct HullParams {
  enum class Kind { Mask, Cylinder };
  Kind kind = Kind::Mask;
  // Mask hull
  double closingDiameter = 0.5e-3;  // m, ball that closes pores open to the outside
  int cellFactor = 2;               // coarse cell = cellFactor voxels
  // Cylinder hull (DESIGN.md default pellet: 6 mm; the phantom's length 12.96 mm)
  double diameter = 6e-3;     // m
  double length = 12.96e-3;   // m
  bool centreGiven = false;   // false: the centre of the CT volume
  std::array<double, 3> centre{0, 0, 0};  // m
};

// Throws InputError naming the field for NaN or out-of-range values.
void validate(const HullParams& p);

// A copy of the 4^3 grid nodes around a point (the packing's near-wall particles each keep one
// between neighbour-list builds: their distances then read 256 contiguous bytes instead of the
// whole hull grid at scattered places).
struct HullPatch {
  static constexpr int kNodes = 4;
  int i0[3] = {0, 0, 0};
  float v[kNodes * kNodes * kNodes];
};

class Hull {
public:
  // Signed distance (m) of point x to the hull surface, positive inside. With grad non-null, also
  // its gradient (unit length away from edges; the outward normal is -grad).
  double distance(const double x[3], double grad[3] = nullptr) const;
  // A lower bound of distance(x), cheap: for a grid hull the smallest node value of the 8^3-cell
  // block around x (trilinear interpolation never goes below its corners; -inf outside the grid),
  // for a cylinder the distance itself. The packing skips the distance where the bound says a
  // particle is far from the wall.
  double lowerBound(const double x[3]) const;
  // distance(x, grad) read from a patch made by makePatch near x: the same value bit for bit (a
  // point that has left the patch's cells is looked up in the grid). A cylinder needs no patch.
  void makePatch(const double x[3], HullPatch& p) const;
  double distance(const HullPatch& p, const double x[3], double grad[3] = nullptr) const;

  double volume() const { return volume_; }         // m^3 of {distance > 0}
  double maxDistance() const { return maxInside_; }  // largest inscribed-sphere radius (m)
  // Axis-aligned box of the inside (m).
  const std::array<double, 3>& lower() const { return lo_; }
  const std::array<double, 3>& upper() const { return hi_; }
  std::string describe() const;  // one line for reports ("cylinder d=6 mm l=12.96 mm", ...)

  // Voxels of g whose centre lies inside (distance > 0).
  BitMask mask(const GridGeometry& g, Progress* progress = nullptr) const;

  static Hull cylinder(double diameter, double length, const std::array<double, 3>& centre);
  // Throws InputError if the mask has no solid voxel or the closed object is empty.
  static Hull fromMask(const BitMask& solid, const HullParams& p, Progress* progress = nullptr);
  static Hull make(const BitMask& solid, const HullParams& p, Progress* progress = nullptr);

private:
  enum class Kind { Cylinder, Grid } kind_ = Kind::Cylinder;
  // cylinder
  double radius_ = 0, halfLength_ = 0;
  std::array<double, 3> centre_{0, 0, 0};
  // grid: node (i,j,k) at origin + (i,j,k) * cell, values in m
  GridGeometry grid_;
  HugeVector<float> sd_;  // huge pages: the packing looks it up at scattered places
  static constexpr int kBlock = 8;                     // cells per block edge of blockMin_
  std::array<int, 3> blocks_{0, 0, 0};
  std::vector<float> blockMin_;  // per block: the smallest node value it interpolates from
  double closing_ = 0;
  int factor_ = 0;
  // derived
  double volume_ = 0, maxInside_ = 0;
  std::array<double, 3> lo_{0, 0, 0}, hi_{0, 0, 0};
  void finishGrid();
};

}  // namespace pbpm
