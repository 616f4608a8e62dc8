// The bond law on SIMD packs (solver/cpu/simd.h) is the scalar law lane by lane, bit for bit: the
// CPU backend's grouped bond loop relies on it for CPU = GPU equality. Random bonds around a pellet's
// coordinates, with the corner cases the law branches on (coincident ends, dt = 0, the stretch
// formed by the caller), in float x 4 (mixed precision) and double x 2.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "solver/cpu/simd.h"
#include "solver/models/bond.h"
#include "solver/models/breakage.h"

namespace pbpm {
namespace {

// The same bits (a NaN's payload may differ between the scalar and the vector unit: NaN = NaN).
template <class T>
bool same(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0 || (a != a && b != b);
}
template <class T>
bool same(const Vec3<T>& a, const Vec3<T>& b) {
  return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z);
}

template <class T, int N>
void checkLanes(unsigned seed, int cases) {
  using P = cpu::Pack<T, N>;
  using L3 = cpu::Lanes3<T, N>;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto vec = [&](double s) { return Vec3<T>{T(s * u(rng)), T(s * u(rng)), T(s * u(rng))}; };
  int mismatches = 0, total = 0;
  for (int c = 0; c < cases; ++c) {
    BondParams<T> par[N];
    T radius[N], rest[N], stretch[N];
    BondEnds<T> ends[N];
    BondHistory<T> hist[N];
    L3 xi, xj, vi, vj, wi, wj, hs, hb;
    P pr, prest, pstretch, ht, pE, pG, pSn, pSt;
    const T dt = (c % 7 == 3) ? T(0) : T(2e-7 * (1.5 + u(rng)));
    const bool given = c % 2 == 1;  // the stretch formed by the caller (mixed precision)
    for (int l = 0; l < N; ++l) {
      par[l] = {T(160e6 * (1 + 0.1 * u(rng))), T(61.5e6), T(30e6), T(30e6)};
      radius[l] = T(50e-6 * (1 + 0.3 * u(rng)));
      const Vec3<T> a = Vec3<T>{T(3e-3), T(3e-3), T(7e-3)} + vec(1e-3);
      Vec3<T> d = vec(280e-6);
      if (c % 11 == 5 && l == 1) d = Vec3<T>{T(0), T(0), T(0)};  // coincident ends
      ends[l] = {a, a + d, vec(0.1), vec(0.1), vec(1e3), vec(1e3)};
      rest[l] = T((c % 11 == 5 && l == 1 ? 280e-6 : double(norm(d))) * (1 + 0.01 * u(rng)));
      stretch[l] = T(1e-7 * u(rng));
      hist[l] = {vec(1e-3), vec(1e-7), T(1e-7 * u(rng))};
      pE.set(l, par[l].youngsModulus), pG.set(l, par[l].shearModulus);
      pSn.set(l, par[l].normalStrength), pSt.set(l, par[l].shearStrength);
      pr.set(l, radius[l]), prest.set(l, rest[l]), pstretch.set(l, stretch[l]);
      xi.set(l, ends[l].xi), xj.set(l, ends[l].xj), vi.set(l, ends[l].vi), vj.set(l, ends[l].vj);
      wi.set(l, ends[l].wi), wj.set(l, ends[l].wj);
      hs.set(l, hist[l].shearForce), hb.set(l, hist[l].bendingMoment);
      ht.set(l, hist[l].torsionMoment);
    }
    const BondParams<P> pp{pE, pG, pSn, pSt};
    BondHistory<P> ph{hs.pack(), hb.pack(), ht};
    const BondLoad<P> pl = bondUpdate(pp, pr, prest,
                                      BondEnds<P>{xi.pack(), xj.pack(), vi.pack(), vj.pack(), wi.pack(), wj.pack()},
                                      P(dt), ph, given ? &pstretch : nullptr);
    const BondStress<P> ps = bondStress(pr, pl.normalForce, ph);
    L3 f, ti, tj, hsOut, hbOut;
    f.unpack(pl.forceJ), ti.unpack(pl.torqueI), tj.unpack(pl.torqueJ);
    hsOut.unpack(ph.shearForce), hbOut.unpack(ph.bendingMoment);
    for (int l = 0; l < N; ++l) {
      BondHistory<T> h = hist[l];
      const BondLoad<T> sl = bondUpdate(par[l], radius[l], rest[l], ends[l], dt, h, given ? &stretch[l] : nullptr);
      const BondStress<T> ss = bondStress(radius[l], sl.normalForce, h);
      const bool ok = same(f.get(l), sl.forceJ) && same(ti.get(l), sl.torqueI) && same(tj.get(l), sl.torqueJ) &&
                      same(pl.normalForce[l], sl.normalForce) && same(pl.length[l], sl.length) &&
                      same(hsOut.get(l), h.shearForce) && same(hbOut.get(l), h.bendingMoment) &&
                      same(ph.torsionMoment[l], h.torsionMoment) && same(ps.normal[l], ss.normal) &&
                      same(ps.shear[l], ss.shear);
      mismatches += !ok;
      ++total;
    }
  }
  EXPECT_EQ(mismatches, 0) << "of " << total << " lanes";
}

TEST(Simd, BondLawOnFourFloatLanesIsTheScalarLawBitForBit) { checkLanes<float, 4>(1, 2000); }
TEST(Simd, BondLawOnEightFloatLanesIsTheScalarLawBitForBit) { checkLanes<float, 8>(2, 1000); }
TEST(Simd, BondLawOnTwoDoubleLanesIsTheScalarLawBitForBit) { checkLanes<double, 2>(3, 4000); }
TEST(Simd, BondLawOnFourDoubleLanesIsTheScalarLawBitForBit) { checkLanes<double, 4>(4, 2000); }

TEST(Simd, FabsAndSqrtAreTheScalarOnes) {
  cpu::Pack<float, 4> a;
  const float v[4] = {-0.0f, 2.0f, -3.5f, 1e-30f};
  for (int l = 0; l < 4; ++l) a.set(l, v[l]);
  const auto f = fabs(a), s = sqrt(fabs(a));
  for (int l = 0; l < 4; ++l) {
    EXPECT_TRUE(same(f[l], std::fabs(v[l])));
    EXPECT_TRUE(same(s[l], std::sqrt(std::fabs(v[l]))));
  }
  const cpu::Pack<double, 2> negZero(-0.0);  // a constant converts lane by lane as the scalar does
  EXPECT_TRUE(std::signbit(negZero[0]) && std::signbit(negZero[1]));
}

}  // namespace
}  // namespace pbpm
