// The network conductivity measure (structure/conductivity.h) on networks with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "structure/conductivity.h"

namespace pbpm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A simple cubic lattice of spacing d with 6-neighbour bonds of area A_b: per axis k_eff/k =
// A_b / d^2 exactly (each column carries k A_b/d per d of temperature drop over a d^2 cell).
Structure lattice(int n, double d, double bondRadius, double stretchX = 1.0) {
  Structure s;
  const auto id = [n](int i, int j, int k) { return std::int64_t((k * n + j) * n + i); };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        s.position.insert(s.position.end(), {i * d * stretchX, j * d, k * d});
        s.radius.push_back(0.7 * d);  // layer + 2 r = 3.5 d: the flux patch edges fall between lattice columns
      }
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          if (ijk[a] + 1 >= n) continue;
          const std::int64_t o = a == 0 ? id(i + 1, j, k) : a == 1 ? id(i, j + 1, k) : id(i, j, k + 1);
          s.pair.insert(s.pair.end(), {id(i, j, k), o});
          s.bondRadius.push_back(bondRadius);
          s.bondLength0.push_back(d);
        }
      }
  return s;
}

TEST(NetworkConductivity, CubicLatticeIsExact) {
  const double d = 260e-6;
  const Structure s = lattice(14, d, d / std::sqrt(kPi));  // A_b = d^2: the continuum's k
  const NetworkConductivity k = networkConductivity(s);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(k.axis[a].ratio, 1.0, 1e-6) << "axis " << a;
  // Half the area: half the conductivity.
  const NetworkConductivity h = networkConductivity(lattice(14, d, d / std::sqrt(2 * kPi)));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(h.axis[a].ratio, 0.5, 1e-6);
}

TEST(NetworkConductivity, ConductanceNormalizationReachesOnePerAxis) {
  const double d = 260e-6;
  // Bonds along x are longer (stretched lattice): x conducts less than y and z before.
  Structure s = lattice(12, d, 0.4 * d, 1.3);
  const ConductanceNormalization r = conductanceNormalize(s, {}, 0.005, 10);
  EXPECT_GT(std::fabs(r.before[0] - r.before[1]), 0.05);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(r.after[a], 1.0, 0.005) << "axis " << a;
}

}  // namespace
}  // namespace pbpm
