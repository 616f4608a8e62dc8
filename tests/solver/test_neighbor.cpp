// The cell-list / Verlet neighbour list against a brute-force pair search, its CSR invariants, the
// skin criterion, and the crowded and degenerate cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "scenes.h"
#include "solver/neighbor.h"
#include "solver/simulation.h"

namespace pbpm {
namespace {

struct Cloud {
  std::vector<Vec3d> x;
  std::vector<double> r;
  std::vector<std::uint8_t> flags;
};

// n polydisperse spheres (R in [50, 150] um) in a box that gives ~8 list entries per particle.
Cloud randomCloud(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double side = 200e-6 * std::cbrt(double(n));
  Cloud c;
  for (std::size_t k = 0; k < n; ++k) {
    c.x.push_back({side * u(rng), side * u(rng), side * u(rng)});
    c.r.push_back(50e-6 + 100e-6 * u(rng));
    c.flags.push_back(kParticleActive);
  }
  return c;
}

void expectConsistent(const NeighbourList<double>& nl, std::size_t n) {
  const auto& pairs = nl.pairs();
  ASSERT_EQ(nl.ownedStart().size(), n + 1);
  for (std::size_t p = 0; p < n; ++p)
    for (std::uint32_t k = nl.ownedStart()[p]; k < nl.ownedStart()[p + 1]; ++k) ASSERT_EQ(pairs[k].i, p);
  EXPECT_TRUE(std::is_sorted(pairs.begin(), pairs.end()));
  std::size_t incoming = 0;
  for (std::size_t p = 0; p < n; ++p)
    for (std::uint32_t e = nl.incomingStart()[p]; e < nl.incomingStart()[p + 1]; ++e, ++incoming)
      ASSERT_EQ(pairs[nl.incoming()[e]].j, p);
  EXPECT_EQ(incoming, pairs.size());  // every pair is seen once from each side
}

TEST(NeighbourList, MatchesBruteForceOnRandomParticles) {
  for (unsigned seed : {1u, 2u, 3u}) {
    Cloud c = randomCloud(3000, seed);
    // Some inactive (removed) particles must not appear.
    for (std::size_t k = 0; k < c.flags.size(); k += 17) c.flags[k] = 0;
    NeighbourList<double> nl;
    nl.build(c.x.size(), c.x.data(), c.r.data(), c.flags.data(), 20e-6);
    const auto ref = bruteForcePairs(c.x.size(), c.x.data(), c.r.data(), c.flags.data(), 20e-6);
    EXPECT_GT(ref.size(), 2000u);
    EXPECT_TRUE(nl.pairs() == ref) << "seed " << seed << ": " << nl.pairs().size() << " vs " << ref.size();
    expectConsistent(nl, c.x.size());
  }
}

TEST(NeighbourList, ValidWhileDisplacementsStayWithinHalfTheSkin) {
  Cloud c = randomCloud(2000, 5);
  const double skin = 20e-6;
  NeighbourList<double> nl;
  nl.build(c.x.size(), c.x.data(), c.r.data(), c.flags.data(), skin);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  double maxDisp = 0;
  for (Vec3d& x : c.x) {
    Vec3d d{g(rng), g(rng), g(rng)};
    d = d * (0.499 * skin / norm(d));  // every particle moves by just under skin/2
    x += d;
    maxDisp = std::max(maxDisp, norm(d));
  }
  EXPECT_FALSE(nl.stale(maxDisp, 0.0));
  const auto touching = bruteForcePairs(c.x.size(), c.x.data(), c.r.data(), c.flags.data(), 0.0);
  for (const ParticlePair& q : touching)
    EXPECT_TRUE(std::binary_search(nl.pairs().begin(), nl.pairs().end(), q)) << q.i << "-" << q.j;
  EXPECT_TRUE(nl.stale(0.51 * skin, 0.0));
  EXPECT_TRUE(nl.stale(0.3 * skin, 0.21 * skin));  // growing radii use up the skin as well
}

// Particles that flew off (a far flier, fragments in several directions, a touching pair far
// away): the grid is hashed, the pellet's particles keep their cells (the old rule enlarged the
// cells until the whole cloud shared a few: O(N^2) per build, 40x the step time of the coupled
// run), and the list is still the brute force's. In float as well (coordinates from the origin in
// double, not from a far box corner).
template <class T>
void farFliers() {
  Cloud c = randomCloud(3000, 4);
  const Vec3d far[] = {{1e3, -2e3, 5e2}, {-1.0, 0.0, 0.0}, {0.0, 2.5, 0.0}, {0.0, 0.0, -40.0}, {3e5, 3e5, 3e5}};
  for (const Vec3d& x : far) {
    c.x.push_back(x);
    c.r.push_back(100e-6);
    c.flags.push_back(kParticleActive);
  }
  c.x.push_back({0.0, 2.5 + 150e-6, 0.0});  // touches the flier at y = 2.5 m
  c.r.push_back(100e-6);
  c.flags.push_back(kParticleActive);
  std::vector<Vec3<T>> x;
  std::vector<T> r;
  for (std::size_t k = 0; k < c.x.size(); ++k) x.push_back(vec3Cast<T>(c.x[k])), r.push_back(T(c.r[k]));
  NeighbourList<T> nl;
  nl.build(x.size(), x.data(), r.data(), c.flags.data(), T(20e-6));
  EXPECT_TRUE(nl.hashed());
  EXPECT_LE(nl.cellCount(), 2 * c.x.size() + 8);
  EXPECT_LE(nl.maxCellOccupancy(), 16u) << "the far particles must not merge the cloud's cells";
  const auto ref = bruteForcePairs(x.size(), x.data(), r.data(), c.flags.data(), T(20e-6));
  const ParticlePair farPair{3002, static_cast<std::uint32_t>(c.x.size() - 1)};
  EXPECT_TRUE(std::binary_search(ref.begin(), ref.end(), farPair));
  EXPECT_TRUE(nl.pairs() == ref) << nl.pairs().size() << " vs " << ref.size();
}

TEST(NeighbourList, FarFliersHashTheGridAndKeepTheCells) {
  farFliers<double>();
  farFliers<float>();
}

TEST(NeighbourList, CompactCloudKeepsTheDenseGrid) {
  Cloud c = randomCloud(3000, 6);
  NeighbourList<double> nl;
  nl.build(c.x.size(), c.x.data(), c.r.data(), c.flags.data(), 20e-6);
  EXPECT_FALSE(nl.hashed());
  EXPECT_LE(nl.maxCellOccupancy(), 16u);
}

// 200 particles jittered by 1 nm around one point: one cell holds them all and every pair overlaps
// by almost a diameter.
Scene crowd() {
  Scene s = test::baseScene(1e-10);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1e-9, 1e-9);
  for (int k = 0; k < 200; ++k) s.particles.push_back(test::particle({u(rng), u(rng), u(rng)}));
  // Two exactly coincident particles: no normal exists; the law picks a fixed one.
  s.particles.push_back(test::particle({5e-3, 0, 0}));
  s.particles.push_back(test::particle({5e-3, 0, 0}));
  return s;
}

TEST(NeighbourList, TwoHundredParticlesInOneCell) {
  const Scene s = crowd();
  Simulation<double> sim(s);
  const auto& p = sim.state().particles;
  EXPECT_EQ(sim.state().contacts.size(), 200u * 199u / 2 + 1);
  const double e0 = sim.energies().total();
  // The crowd explodes; it must stay finite, conserve momentum and lose energy (e = 0.5).
  sim.run(300);
  Vec3d momentum{};
  double scale = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    ASSERT_TRUE(std::isfinite(p.position[k].x + p.position[k].y + p.position[k].z)) << k;
    momentum += p.velocity[k] * p.mass[k];
    scale += norm(p.velocity[k]) * p.mass[k];
  }
  EXPECT_LT(norm(momentum), 1e-12 * scale);
  EXPECT_LT(sim.energies().total(), e0);
  EXPECT_GT(p.position[201].x - p.position[200].x, 0.0);  // the coincident pair separated along +x
  // The list after the explosion still matches the brute force.
  std::vector<Vec3d> x(p.position.begin(), p.position.end());
  const auto ref = bruteForcePairs(x.size(), x.data(), p.radius.data(), p.flags.data(), 0.0);
  for (const ParticlePair& q : ref)
    EXPECT_TRUE(std::binary_search(sim.state().contacts.pair.begin(), sim.state().contacts.pair.end(), q));
}

}  // namespace
}  // namespace pbpm
