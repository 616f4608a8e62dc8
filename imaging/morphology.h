#pragma once
// Binary morphology on BitMask with an exact Euclidean ball, and flood fill from the domain
// boundary: the building blocks of the external-surface detection of Sect. 2.5.2.
//
// Why a bit-packed dense mask and not OpenVDB's dilateActiveValues: OpenVDB has no exact ball
// (its NN_FACE_EDGE_VERTEX steps give a cube, -5 % boundary voxels, see BUILD-NOTES.md), and ITK's
// exact flat ball is ~80 s on a pellet-sized volume. The ball {d : |d|^2 <= R^2} is the union of
// x-chords over the (dy, dz) offsets with dy^2 + dz^2 <= R^2, each of half-width
// floor(sqrt(R^2 - dy^2 - dz^2)); a chord is a shift-OR of whole 64-voxel words, so a radius-4
// dilation is 49 word-row ORs per row over precomputed x-dilated copies.
#include <cstdint>
#include <vector>

#include "common/progress.h"
#include "imaging/bitmask.h"

namespace pbpm {

// One chord of a ball: all offsets (dx, dy, dz) with |dx| <= halfWidth.
struct BallChord {
  int dy, dz, halfWidth;
};

// The exact digital Euclidean ball of radius `radius` (in voxels; may be fractional):
// offsets d with d·d <= radius² (+1e-9 to make integer radii inclusive). Radius 4 -> 257 voxels.
struct Ball {
  double radius = 0;
  int reach = 0;  // max |component| of any offset
  std::vector<BallChord> chords;
  std::size_t voxelCount() const;
};
Ball makeBall(double radiusVoxels);

// Ball radius in voxels for a probe sphere of the given diameter (m): round(diameter/voxel)/2, the
// paper's "100 um or 8 voxels" at 12 um (radius 4). Throws InputError for non-positive values.
double probeRadiusVoxels(double diameter, double voxelSize);

// out = in (+) ball. Voxels outside the domain count as empty.
BitMask dilate(const BitMask& in, const Ball& ball);
// out = in (-) ball = {v : v + b in `in` for every offset b}. Voxels outside the domain count as
// empty, so nothing within the ball's reach of the domain boundary survives unless padded.
BitMask erode(const BitMask& in, const Ball& ball);

// Voxels of `open` that are 6-connected through `open` to a voxel on the domain boundary.
// Run-length encoding of every row + union-find: one pass, memory proportional to the runs.
BitMask floodFillFromBoundary(const BitMask& open);

// Voxels of `m` with at least one of their 6 face neighbours outside `m` (outside the domain counts
// as outside).
BitMask innerBoundary(const BitMask& m);

// A copy of `m` with `margin` empty voxels added on every side (geometry origin moved accordingly),
// and the inverse (cropping back to the original geometry).
BitMask pad(const BitMask& m, int margin);
BitMask crop(const BitMask& m, const GridGeometry& target);
// The smallest sub-grid of m's grid that holds every on-voxel (m's own geometry if m is empty).
GridGeometry boundingGrid(const BitMask& m);

// Bitwise helpers over masks of identical geometry.
BitMask complement(const BitMask& m);
void andInPlace(BitMask& a, const BitMask& b);
void orInPlace(BitMask& a, const BitMask& b);
void andNotInPlace(BitMask& a, const BitMask& b);  // a &= ~b

}  // namespace pbpm
