// convertState (solver/state_convert.h), the bridge between a float run and its float64 results
// file: double -> float -> double gives every real rounded to float once (and nothing else
// changes); float -> double -> float gives back the float state bit for bit, which is what a float
// checkpoint/restart relies on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "solver/state_convert.h"

namespace pbpm {
namespace {

// Reals of all magnitudes a state holds (1e-30 .. 1e10, both signs), plus values that round
// (most doubles) and the edge cases: zero, -0, the smallest float normal.
struct Reals {
  std::mt19937_64 rng{20240611};
  int n = 0;
  double operator()() {
    ++n;
    if (n % 97 == 0) return -0.0;
    if (n % 89 == 0) return double(std::numeric_limits<float>::min());
    if (n % 83 == 0) return 0.0;
    std::uniform_real_distribution<double> e(-30, 10), m(1, 10);
    const double v = m(rng) * std::pow(10.0, e(rng));
    return (rng() & 1) ? v : -v;
  }
  Vec3d vec() { return {(*this)(), (*this)(), (*this)()}; }
};

State<double> sampleState() {
  Reals r;
  State<double> s;
  const std::size_t n = 40, m = 30, w = 3, k = 25;
  auto& p = s.particles;
  for (std::size_t i = 0; i < n; ++i) {
    p.position.push_back(r.vec()), p.velocity.push_back(r.vec()), p.angularVelocity.push_back(r.vec());
    p.force.push_back(r.vec()), p.torque.push_back(r.vec());
    p.radius.push_back(r()), p.mass.push_back(r()), p.inertia.push_back(r());
    p.material.push_back(std::uint16_t(i % 3)), p.flags.push_back(std::uint8_t(i % 4));
  }
  auto& b = s.bonds;
  for (std::size_t i = 0; i < m; ++i) {
    b.pair.push_back({std::uint32_t(i), std::uint32_t(i + 1)});
    b.radius.push_back(r()), b.restLength.push_back(r()), b.material.push_back(std::uint16_t(i % 2));
    b.shearForce.push_back(r.vec()), b.bendingMoment.push_back(r.vec());
    b.torsionMoment.push_back(r()), b.status.push_back(std::uint8_t(i % 5));
  }
  for (std::size_t i = 0; i < w; ++i) {
    s.walls.plane.push_back({r.vec(), r.vec(), r.vec()});
    s.walls.material.push_back(std::uint16_t(i));
    s.walls.name.push_back("wall" + std::to_string(i));
  }
  for (std::size_t i = 0; i < k; ++i) s.contacts.pair.push_back({std::uint32_t(i), std::uint32_t(2 * i + 1)}), s.contacts.shear.push_back(r.vec());
  for (std::size_t i = 0; i < n * w; ++i) s.wallShear.push_back(r.vec());
  s.time = 1.0 / 3.0;  // double whatever T is: must not be rounded
  s.step = (std::uint64_t(1) << 40) + 7;
  return s;
}

// Every real of a state in a fixed order, widened to double, for element-wise comparisons.
template <class T>
std::vector<double> reals(const State<T>& s) {
  std::vector<double> out;
  auto one = [&](T v) { out.push_back(double(v)); };
  auto vec = [&](const std::vector<Vec3<T>>& v) {
    for (const auto& x : v) one(x.x), one(x.y), one(x.z);
  };
  auto sca = [&](const std::vector<T>& v) {
    for (T x : v) one(x);
  };
  const auto& p = s.particles;
  vec(p.position), vec(p.velocity), vec(p.angularVelocity), vec(p.force), vec(p.torque);
  sca(p.radius), sca(p.mass), sca(p.inertia);
  const auto& b = s.bonds;
  sca(b.radius), sca(b.restLength), vec(b.shearForce), vec(b.bendingMoment), sca(b.torsionMoment);
  for (const auto& w : s.walls.plane) vec({w.point, w.normal, w.velocity});
  vec(s.contacts.shear), vec(s.wallShear);
  return out;
}

template <class A, class B>
void expectSameNonReals(const State<A>& a, const State<B>& b) {
  EXPECT_EQ(a.particles.material, b.particles.material);
  EXPECT_EQ(a.particles.flags, b.particles.flags);
  EXPECT_TRUE(a.bonds.pair == b.bonds.pair);
  EXPECT_EQ(a.bonds.material, b.bonds.material);
  EXPECT_EQ(a.bonds.status, b.bonds.status);
  EXPECT_EQ(a.walls.material, b.walls.material);
  EXPECT_EQ(a.walls.name, b.walls.name);
  EXPECT_TRUE(a.contacts.pair == b.contacts.pair);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.step, b.step);
}

std::uint64_t bits(double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

TEST(StateConvert, DoubleToFloatToDoubleIsFloatRounding) {
  const State<double> d = sampleState();
  const State<float> f = convertState<float>(d);
  const State<double> back = convertState<double>(f);
  const std::vector<double> x = reals(d), y = reals(back);
  ASSERT_EQ(x.size(), y.size());
  ASSERT_EQ(x.size(), 3u * (5 * 40 + 2 * 30 + 3 * 3 + 25 + 40 * 3) + 3 * 40 + 3 * 30);
  std::size_t changed = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    EXPECT_EQ(bits(y[k]), bits(double(float(x[k])))) << "real " << k << ": " << x[k];
    changed += y[k] != x[k];
  }
  EXPECT_GT(changed, x.size() / 2);  // the sample is not made of floats already
  expectSameNonReals(d, back);
  EXPECT_EQ(back.time, 1.0 / 3.0);
}

TEST(StateConvert, FloatToDoubleToFloatIsIdentity) {
  const State<float> f = convertState<float>(sampleState());
  const State<float> again = convertState<float>(convertState<double>(f));
  const auto same = [](const auto& a, const auto& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
  };
  const auto& p = f.particles;
  const auto& q = again.particles;
  EXPECT_TRUE(same(p.position, q.position) && same(p.velocity, q.velocity) && same(p.angularVelocity, q.angularVelocity));
  EXPECT_TRUE(same(p.force, q.force) && same(p.torque, q.torque));
  EXPECT_TRUE(same(p.radius, q.radius) && same(p.mass, q.mass) && same(p.inertia, q.inertia));
  const auto& b = f.bonds;
  const auto& c = again.bonds;
  EXPECT_TRUE(same(b.radius, c.radius) && same(b.restLength, c.restLength));
  EXPECT_TRUE(same(b.shearForce, c.shearForce) && same(b.bendingMoment, c.bendingMoment) &&
              same(b.torsionMoment, c.torsionMoment));
  EXPECT_TRUE(same(f.walls.plane, again.walls.plane));
  EXPECT_TRUE(same(f.contacts.shear, again.contacts.shear));
  EXPECT_TRUE(same(f.wallShear, again.wallShear));
  expectSameNonReals(f, again);
  // -0 keeps its sign through both conversions.
  const std::vector<double> x = reals(f);
  EXPECT_TRUE(std::any_of(x.begin(), x.end(), [](double v) { return v == 0 && std::signbit(v); }));
}

}  // namespace
}  // namespace pbpm
