#pragma once
// The radial compression test's curves and numbers (Sect. 3.4, Fig. 9-10) from a run's history
// (docs/compression.md): the platen force against the strain (the platens' summed displacement
// divided by the raw pellet diameter, the paper's definition), the bonds broken per 1 % strain,
// the fraction of particles with a significant particle-particle force and the broken bonds of
// those particles against the others. Header-only, no dependencies: porecompare and the tests use
// it; bench/compression/speed_study.py computes the same from the CSV.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace pbpm {

struct CompressionHistory {               // one entry per history row
  std::vector<double> displacementA, displacementB;  // m, each platen along its own normal (wall<i>_displacement)
  std::vector<double> forceA, forceB;                // N, |force| on each platen
  std::vector<double> brokenBonds;                   // count since the start of this run
  std::vector<double> contactFraction, brokenPerContactParticle, brokenPerOtherParticle;
};

struct CompressionCurve {
  std::vector<double> strain, force;      // force = mean of the two platens' |F|
  std::vector<double> brokenFraction;     // of the run's bonds
  std::vector<double> contactFraction;    // as the history
  double peakForce = 0, peakStrain = 0;   // N, 1: the largest force and where
  double finalStrain = 0, finalBrokenFraction = 0;
  // Broken-bond fraction added in each 1 % strain interval [k %, (k+1) %) that the run completed,
  // and their mean (the paper: ~5 % of the bonds per 1 % strain).
  std::vector<double> brokenPerPercent;
  double meanBrokenPerPercent = std::numeric_limits<double>::quiet_NaN();
  // At the end: broken bonds per particle with a significant contact force / per other particle.
  double brokenRatioContactToOther = std::numeric_limits<double>::quiet_NaN();
};

// bonds: the run's bond count; rawDiameter > 0 (m).
inline CompressionCurve compressionCurve(const CompressionHistory& h, double bonds, double rawDiameter) {
  CompressionCurve c;
  const std::size_t n = std::min({h.displacementA.size(), h.displacementB.size(), h.forceA.size(), h.forceB.size(),
                                  h.brokenBonds.size()});
  for (std::size_t k = 0; k < n; ++k) {
    c.strain.push_back((h.displacementA[k] + h.displacementB[k]) / rawDiameter);
    c.force.push_back(0.5 * (std::fabs(h.forceA[k]) + std::fabs(h.forceB[k])));
    c.brokenFraction.push_back(bonds > 0 ? h.brokenBonds[k] / bonds : 0.0);
    c.contactFraction.push_back(k < h.contactFraction.size() ? h.contactFraction[k]
                                                             : std::numeric_limits<double>::quiet_NaN());
    if (c.force.back() > c.peakForce) c.peakForce = c.force.back(), c.peakStrain = c.strain.back();
  }
  if (!n) return c;
  c.finalStrain = c.strain.back();
  c.finalBrokenFraction = c.brokenFraction.back();
  // Broken fraction at strain e by linear interpolation (strain grows monotonically with time).
  const auto brokenAt = [&](double e) {
    for (std::size_t k = 1; k < n; ++k)
      if (c.strain[k] >= e) {
        const double w = c.strain[k] > c.strain[k - 1] ? (e - c.strain[k - 1]) / (c.strain[k] - c.strain[k - 1]) : 1.0;
        return c.brokenFraction[k - 1] + w * (c.brokenFraction[k] - c.brokenFraction[k - 1]);
      }
    return c.brokenFraction.back();
  };
  double sum = 0;
  for (int k = 0; (k + 1) * 0.01 <= c.finalStrain + 1e-12; ++k) {
    c.brokenPerPercent.push_back(brokenAt((k + 1) * 0.01) - brokenAt(k * 0.01));
    sum += c.brokenPerPercent.back();
  }
  if (!c.brokenPerPercent.empty()) c.meanBrokenPerPercent = sum / double(c.brokenPerPercent.size());
  if (!h.brokenPerContactParticle.empty() && !h.brokenPerOtherParticle.empty() && h.brokenPerOtherParticle.back() > 0)
    c.brokenRatioContactToOther = h.brokenPerContactParticle.back() / h.brokenPerOtherParticle.back();
  return c;
}

}  // namespace pbpm
