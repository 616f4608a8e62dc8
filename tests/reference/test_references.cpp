// Self-checks of the two independent reference solutions the validation tests compare against:
//   * cylinder_conduction.h   (analytic Bessel-Fourier product solution, finite cylinder)
//   * single_particle_ode.h   (lumped particle: heating, heat-limited drying plateau, pyrolysis)
// Each check states its tolerance and why. The last test prints the default 1173 K / 673 K
// single-particle numbers that the solver comparison uses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "reference/cylinder_conduction.h"
#include "reference/single_particle_ode.h"

namespace pbpm::reference {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ============================================================================================
// Cylinder
// ============================================================================================

// J0 zeros: the first three against tabulated values (Abramowitz & Stegun Table 9.5, 15
// digits, tolerance 1e-13), and large ones against McMahon's expansion, whose first omitted term
// is O(beta^-7) < 1e-13 for n >= 20. Tolerance there 2e-14 relative: libstdc++'s J0 has absolute
// errors up to ~1e-13 near x ~ 600 (checked against mpmath), which moves the 200th zero by 5e-12.
TEST(CylinderReference, J0Zeros) {
  const auto z = besselJ0Zeros(200);
  ASSERT_EQ(z.size(), 200u);
  EXPECT_NEAR(z[0], 2.404825557695773, 1e-13);
  EXPECT_NEAR(z[1], 5.520078110286311, 1e-13);
  EXPECT_NEAR(z[2], 8.653727912911013, 1e-13);
  for (int n : {20, 50, 100, 200}) {
    const double b = (n - 0.25) * kPi;
    const double mcMahon = b + 1 / (8 * b) - 31 / (384 * std::pow(b, 3)) + 3779 / (15360 * std::pow(b, 5));
    EXPECT_NEAR(z[n - 1], mcMahon, 2e-14 * mcMahon) << "n = " << n;
  }
  EXPECT_NEAR(z[99], 313.3742660775278, 1e-11);  // mpmath besseljzero(0, 100)
  for (std::size_t i = 1; i < z.size(); ++i) EXPECT_GT(z[i] - z[i - 1], 3.0);
}

// First eigenvalues and coefficients against Incropera Table 5.1 (4 decimals: tolerance half a
// unit of the last digit plus round-off, 5.1e-5).
TEST(CylinderReference, EigenvaluesMatchIncroperaTable51) {
  struct Row {
    double Bi, wallLambda, wallC, cylZeta, cylC;
  };
  for (const Row& row : {Row{0.1, 0.3111, 1.0161, 0.4417, 1.0246}, Row{1.0, 0.8603, 1.1191, 1.2558, 1.2071},
                         Row{10.0, 1.4289, 1.2620, 2.1795, 1.5677}}) {
    const double l1 = planeWallEigenvalues(row.Bi, 1)[0];
    const double z1 = cylinderEigenvalues(row.Bi, 1)[0];
    EXPECT_NEAR(l1, row.wallLambda, 5.1e-5) << "Bi = " << row.Bi;
    EXPECT_NEAR(planeWallCoefficient(l1), row.wallC, 5.1e-5) << "Bi = " << row.Bi;
    EXPECT_NEAR(z1, row.cylZeta, 5.1e-5) << "Bi = " << row.Bi;
    EXPECT_NEAR(cylinderCoefficient(z1), row.cylC, 5.1e-5) << "Bi = " << row.Bi;
  }
}

// Every root satisfies its transcendental equation (residual relative to the size of the terms,
// 1e-12: solved to the last bit), lies in its bracket, and the roots increase.
TEST(CylinderReference, EigenvaluesSatisfyTheirEquations) {
  for (double Bi : {1e-3, 0.5, 3.0, 100.0, 1e6}) {
    const auto l = planeWallEigenvalues(Bi, 200);
    const auto z = cylinderEigenvalues(Bi, 200);
    const auto j0 = besselJ0Zeros(200);
    for (int i = 0; i < 200; ++i) {
      const double rw = l[i] * std::sin(l[i]) - Bi * std::cos(l[i]);
      EXPECT_LT(std::abs(rw), 1e-12 * (l[i] + Bi)) << "wall Bi " << Bi << " m " << i + 1;
      EXPECT_GE(l[i], i * kPi);
      EXPECT_LE(l[i], i * kPi + 0.5 * kPi);
      const double rc = z[i] * besselJ1(z[i]) - Bi * besselJ0(z[i]);
      EXPECT_LT(std::abs(rc), 1e-12 * (z[i] + Bi)) << "cyl Bi " << Bi << " n " << i + 1;
      EXPECT_GT(z[i], i == 0 ? 0.0 : j0[i - 1]);
      EXPECT_LT(z[i], j0[i]);
    }
  }
}

// Pellet-like cylinder: R = 3 mm, L = 10 mm (H/R = 5/3), wood-like k and rho c.
CylinderConduction pelletCylinder(double h) {
  return CylinderConduction{3e-3, 10e-3, 0.2, 1200.0 * 1500.0, h, 300.0, 1173.0};
}

// At Fo_r = 1e-3 the heat has penetrated ~2 sqrt(Fo) R = 0.06 R: at points >= 0.5 R (and 0.5 H)
// from the surface the exact solution differs from T0 by ~erfc(8) ~ 1e-29. The series must give
// T0 to 1e-6 of theta_i (it does to ~1e-13: the residual is round-off of 200 terms).
TEST(CylinderReference, SmallTimeInteriorEqualsInitial) {
  const auto c = pelletCylinder(550.0);
  const double R = 3e-3, H = 5e-3;
  const double t = 1e-3 * R * R / c.alpha();
  for (double r : {0.0, 0.25 * R, 0.5 * R})
    for (double z : {0.0, 0.3 * H, -0.5 * H}) {
      const double ratio = (c.temperature(r, z, t) - 1173.0) / (300.0 - 1173.0);
      EXPECT_NEAR(ratio, 1.0, 1e-6) << "r " << r << " z " << z;
    }
  // Near the surface the solution has already changed: the series is not trivially 1.
  EXPECT_LT((c.temperature(R, 0.0, t) - 1173.0) / (300.0 - 1173.0), 0.999);
}

// The plane-wall factor at early time equals the semi-infinite solid with convection
// (Incropera Eq. 5.60): theta/theta_i = erf(xi) + exp(Bi x/H + Bi^2 Fo) erfc(xi + Bi sqrt(Fo)),
// x = H - z, xi = (x/H) / (2 sqrt(Fo)); the reflection from the far face is ~erfc(1/sqrt(Fo)),
// zero at Fo = 1e-3. Tolerance 1e-10 of theta_i (round-off of the sums).
TEST(CylinderReference, EarlyTimeWallMatchesSemiInfiniteSolid) {
  for (double h : {50.0, 550.0, 5000.0}) {
    const auto c = pelletCylinder(h);
    const double H = 5e-3, Bi = c.biotAxial();
    const double Fo = 1e-3, t = Fo * H * H / c.alpha();
    for (double xh : {0.0, 0.01, 0.03, 0.1, 0.2}) {
      const double xi = xh / (2 * std::sqrt(Fo));
      const double exact =
          std::erf(xi) + std::exp(Bi * xh + Bi * Bi * Fo) * std::erfc(xi + Bi * std::sqrt(Fo));
      EXPECT_NEAR(c.axialFactor(H * (1 - xh), t), exact, 1e-10) << "h " << h << " x/H " << xh;
      EXPECT_NEAR(c.axialFactor(-H * (1 - xh), t), exact, 1e-10) << "h " << h << " x/H " << xh;
    }
  }
}

// Large time: once the second term is negligible the series equals the one-term approximation
// theta/theta_i = C_1 exp(-zeta_1^2 Fo_r) J0(zeta_1 r/R) * D_1 exp(-lambda_1^2 Fo_z) cos(lambda_1 z/H).
// At Fo_r = 5 the second terms are < 3e-9 of the first (asserted); tolerance 1e-7 relative.
TEST(CylinderReference, LargeTimeOneTermApproximation) {
  const double R = 3e-3, H = 5e-3;
  const auto c = pelletCylinder(0.2 / R);  // Bi_r = 1, Bi_z = 5/3
  const double t = 5.0 * R * R / c.alpha();
  const double Fr = c.fourierRadial(t), Fz = c.fourierAxial(t);
  const auto& z = c.radialEigenvalues();
  const auto& l = c.axialEigenvalues();
  EXPECT_LT(std::exp(-(z[1] * z[1] - z[0] * z[0]) * Fr), 3e-9);
  EXPECT_LT(std::exp(-(l[1] * l[1] - l[0] * l[0]) * Fz), 3e-9);
  for (double r : {0.0, 0.5 * R, R})
    for (double zz : {0.0, 0.5 * H, H}) {
      const double one = c.radialCoefficients()[0] * std::exp(-z[0] * z[0] * Fr) * besselJ0(z[0] * r / R) *
                         c.axialCoefficients()[0] * std::exp(-l[0] * l[0] * Fz) * std::cos(l[0] * zz / H);
      const double series = (c.temperature(r, zz, t) - 1173.0) / (300.0 - 1173.0);
      EXPECT_NEAR(series / one, 1.0, 1e-7) << "r " << r << " z " << zz;
    }
}

// The solution is even in z (cos terms only): exact up to round-off, 1e-12 K.
TEST(CylinderReference, SymmetricInZ) {
  const auto c = pelletCylinder(550.0);
  for (double t : {0.5, 5.0, 50.0})
    for (double r : {0.0, 1e-3, 3e-3})
      for (double z : {0.5e-3, 2e-3, 5e-3}) EXPECT_NEAR(c.temperature(r, z, t), c.temperature(r, -z, t), 1e-12);
}

// Bi = 1e6 (h -> infinity): the surface tends to T_inf. The exact surface value is
// theta_s = -(k/h) dtheta/dn = O(theta_i / (Bi sqrt(pi Fo))) ~ 1e-6 theta_i at Fo_r = 0.1;
// tolerance 1e-4 theta_i on mantle, end face and edge, while the centre is still far from T_inf.
TEST(CylinderReference, LargeBiotSurfaceGoesToAmbient) {
  const double R = 3e-3, H = 5e-3;
  const auto c = pelletCylinder(1e6 * 0.2 / R);
  ASSERT_NEAR(c.biotRadial(), 1e6, 1e-6);
  const double t = 0.1 * R * R / c.alpha();
  const double thetaI = 300.0 - 1173.0;
  EXPECT_LT(std::abs(c.temperature(R, 0.0, t) - 1173.0), 1e-4 * std::abs(thetaI));
  EXPECT_LT(std::abs(c.temperature(0.0, H, t) - 1173.0), 1e-4 * std::abs(thetaI));
  EXPECT_LT(std::abs(c.temperature(R, -H, t) - 1173.0), 1e-4 * std::abs(thetaI));
  EXPECT_GT(std::abs(c.temperature(0.5 * R, 0.0, t) - 1173.0), 0.1 * std::abs(thetaI));  // interior
}

// The series solves the PDE and the boundary conditions: in normalised units (R = 1, L = 3,
// k = rho c = 1, Bi_r = 2, Bi_z = 3, theta_i = 1) Richardson-extrapolated finite differences
// (error O(d^4) ~ 1e-9, round-off ~1e-10) of dT/dt = alpha (T_rr + T_r/r + T_zz) in the interior
// and of -k dT/dn = h T at r = R and z = H. Tolerance 1e-6 relative.
TEST(CylinderReference, SolvesHeatEquationAndRobinConditions) {
  const CylinderConduction c{1.0, 3.0, 1.0, 1.0, 2.0, 1.0, 0.0};
  // Central first / second differences and the second-order one-sided first difference (at the
  // upper end), each Richardson-extrapolated from steps d and d/2.
  auto rich = [](auto D, double d) { return (4 * D(0.5 * d) - D(d)) / 3; };
  auto d1 = [&](auto f, double x, double d) {
    return rich([&](double s) { return (f(x + s) - f(x - s)) / (2 * s); }, d);
  };
  auto d2 = [&](auto f, double x, double d) {
    return rich([&](double s) { return (f(x + s) - 2 * f(x) + f(x - s)) / (s * s); }, d);
  };
  auto d1end = [&](auto f, double x, double d) {
    return rich([&](double s) { return (3 * f(x) - 4 * f(x - s) + f(x - 2 * s)) / (2 * s); }, d);
  };
  const double d = 4e-3;
  for (double t : {0.05, 0.1, 0.5}) {
    for (double r : {0.3, 0.7})
      for (double z : {0.0, 0.9}) {
        const double Tt = d1([&](double tt) { return c.temperature(r, z, tt); }, t, 1e-2 * t);
        const double Tr = d1([&](double rr) { return c.temperature(rr, z, t); }, r, d);
        const double Trr = d2([&](double rr) { return c.temperature(rr, z, t); }, r, d);
        const double Tzz = d2([&](double zz) { return c.temperature(r, zz, t); }, z, d);
        EXPECT_NEAR((Trr + Tr / r + Tzz) / Tt, 1.0, 1e-6) << "t " << t << " r " << r << " z " << z;
      }
    for (double z : {0.0, 1.0}) {  // mantle r = R: -k dT/dr = h T
      const double dTdr = d1end([&](double rr) { return c.temperature(rr, z, t); }, 1.0, d);
      EXPECT_NEAR(-dTdr / (2.0 * c.temperature(1.0, z, t)), 1.0, 1e-6) << "mantle t " << t << " z " << z;
    }
    for (double r : {0.0, 0.6}) {  // end face z = H = 1.5: -k dT/dz = h T
      const double dTdz = d1end([&](double zz) { return c.temperature(r, zz, t); }, 1.5, d);
      EXPECT_NEAR(-dTdz / (2.0 * c.temperature(r, 1.5, t)), 1.0, 1e-6) << "end t " << t << " r " << r;
    }
  }
}

// meanTemperature equals the volume average of the product solution, i.e. the product of the
// Simpson averages (2000 panels) of radialFactor over r (weight 2 r / R^2) and of axialFactor
// over z (error ~1e-12 at these times, Fo_r >= 0.06). Tolerance 1e-9 of theta_i.
TEST(CylinderReference, MeanTemperatureIsVolumeAverage) {
  const double R = 3e-3, H = 5e-3;
  const auto c = pelletCylinder(550.0);
  for (double t : {5.0, 20.0, 200.0}) {
    const int n = 2000;
    double sr = 0.0, sz = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      const double r = R * i / n, z = -H + 2 * H * i / n;
      sr += w * (2 * r / (R * R)) * c.radialFactor(r, t);
      sz += w * c.axialFactor(z, t);
    }
    sr *= R / n / 3;
    sz *= (2 * H / n / 3) / (2 * H);
    const double thetaI = 300.0 - 1173.0;
    EXPECT_NEAR((c.meanTemperature(t) - 1173.0) / thetaI, sr * sz, 1e-9) << "t " << t;
  }
}

// Bi -> 0: the mean temperature follows the lumped capacitance law
// theta/theta_i = exp(-h (A/V) t / (rho c)), A/V = 2/R + 2/L; the relative deviation of the
// exponent is O(Bi) (here Bi_r = 1e-3): tolerance 2e-3 relative at exponents 0.5 and 2.
TEST(CylinderReference, SmallBiotIsLumped) {
  const double R = 3e-3, L = 10e-3, k = 0.2, rc = 1.8e6;
  const double h = 1e-3 * k / R;
  const CylinderConduction c{R, L, k, rc, h, 300.0, 1173.0};
  for (double expo : {0.5, 2.0}) {
    const double t = expo * rc / (h * (2 / R + 2 / L));
    const double lumped = std::exp(-expo);
    EXPECT_NEAR((c.meanTemperature(t) - 1173.0) / (300.0 - 1173.0) / lumped, 1.0, 2e-3);
  }
}

TEST(CylinderReference, RejectsBadInput) {
  EXPECT_THROW((CylinderConduction{-1, 1, 1, 1, 1, 0, 1}), std::invalid_argument);
  const CylinderConduction c{1, 2, 1, 1, 1, 0, 1};
  EXPECT_THROW(c.temperature(0, 0, -1), std::domain_error);
  EXPECT_THROW(c.temperature(1.1, 0, 1), std::out_of_range);
  EXPECT_THROW(c.temperature(0, 1.1, 1), std::out_of_range);
  EXPECT_THROW(c.temperature(0, 0, 1e-7), std::domain_error);  // too early for 200 terms
  EXPECT_EQ(c.temperature(0.5, 0.5, 0.0), 0.0);                 // t = 0: initial temperature
  const CylinderConduction insulated{1, 2, 1, 1, 0, 5, 1};
  EXPECT_EQ(insulated.temperature(1, 1, 10), 5.0);
}

// ============================================================================================
// Single particle
// ============================================================================================

constexpr double kR0 = 130e-6, kRho = 1200.0;
const double kM0 = kRho * 4.0 / 3.0 * kPi * kR0 * kR0 * kR0;
const double kArea = 4 * kPi * kR0 * kR0;

SingleParticleState wetParticle() { return wetSphere(kR0, kRho, 0.08, 300.0); }

// Eq. 32 with e_p = 0.9, B = 0.667: x = 0.9 / (0.1 * 0.667) = 13.4933, e_b = 0.96546.
TEST(SingleParticleReference, BedEmissivityEq32) {
  const double x = 0.9 / (0.1 * 0.667);
  EXPECT_DOUBLE_EQ(bedEmissivity(0.9, 0.667), std::sqrt(x * x + 2 * x) - x);
  EXPECT_NEAR(bedEmissivity(0.9, 0.667), 0.96546, 1e-5);
  EXPECT_DOUBLE_EQ(SingleParticleParams{}.eps_b, bedEmissivity(0.9, 0.667));
  const auto s = wetParticle();
  EXPECT_NEAR(s.mM + s.mB, kM0, 1e-15 * kM0);
  EXPECT_NEAR(s.mM, 0.08 * kM0, 1e-15 * kM0);
}

// Constant c, no kinetics, no radiation: Newton heating of mass m = mM0 + mB0,
//   T = T_bed + (T0 - T_bed) exp(-t / tau), tau = m c / (h A),
// plateau start t_s = tau ln((T_bed - T0) / (T_bed - T_vap)), duration mM0 dh_dry / (h A (T_bed - T_vap))
// with mM falling linearly, then Newton heating of mB0 from T_vap. Tolerance 1e-8 relative
// (on T - T_bed relative to T0 - T_bed, on the times, on mM relative to mM0): the integration is
// to rtol 1e-10 and the events are located to 1e-13 s.
TEST(SingleParticleReference, NewtonHeatingAndPlateauAnalytic) {
  SingleParticleParams p;
  p.constantHeatCapacity = true;
  p.c_const = 1500.0;
  p.kinetics = false;
  p.radiation = false;
  const auto s0 = wetParticle();
  const double hA = p.h * kArea, Tb = p.T_bed, Tv = p.T_vap;
  const double tau = (s0.mM + s0.mB) * p.c_const / hA, tau2 = s0.mB * p.c_const / hA;
  const double ts = tau * std::log((Tb - s0.T) / (Tb - Tv));
  const double dur = s0.mM * p.dh_dry / (hA * (Tb - Tv));
  const double te = ts + dur;

  std::vector<double> times;
  for (int i = 1; i <= 20; ++i) times.push_back(ts * i / 21.0);     // heating
  for (int i = 1; i <= 20; ++i) times.push_back(ts + dur * i / 21.0);  // plateau
  for (int i = 1; i <= 20; ++i) times.push_back(te + 0.05 * i);    // after
  const SingleParticleReference ref(p, s0);
  const auto sol = ref.solve(te + 1.0, times);
  ASSERT_EQ(sol.samples.size(), times.size());
  EXPECT_NEAR(sol.plateauStart / ts, 1.0, 1e-8);
  EXPECT_NEAR((sol.plateauEnd - sol.plateauStart) / dur, 1.0, 1e-8);
  for (const auto& s : sol.samples) {
    if (s.t < ts) {
      const double T = Tb + (s0.T - Tb) * std::exp(-s.t / tau);
      EXPECT_NEAR((s.T - T) / (s0.T - Tb), 0.0, 1e-8) << "heating t " << s.t;
      EXPECT_EQ(s.mM, s0.mM);
      EXPECT_FALSE(s.plateau);
    } else if (s.t < te) {
      EXPECT_EQ(s.T, Tv) << "plateau t " << s.t;
      EXPECT_TRUE(s.plateau);
      const double mM = s0.mM - hA * (Tb - Tv) * (s.t - ts) / p.dh_dry;
      EXPECT_NEAR((s.mM - mM) / s0.mM, 0.0, 1e-8) << "plateau t " << s.t;
    } else {
      const double T = Tb + (Tv - Tb) * std::exp(-(s.t - te) / tau2);
      EXPECT_NEAR((s.T - T) / (s0.T - Tb), 0.0, 1e-8) << "after t " << s.t;
      EXPECT_EQ(s.mM, 0.0);
    }
    EXPECT_EQ(s.mB, s0.mB);
  }
}

// Temperature-dependent c_B = 1500 + T (dry biomass, no kinetics, no radiation) has the closed
// form t(T) = (mB / (h A)) [(1500 + T_bed) ln((T_bed - T0)/(T_bed - T)) - (T - T0)]. At those
// times T must be the target to 1e-8 of (T_bed - T0).
TEST(SingleParticleReference, VariableHeatCapacityAnalytic) {
  SingleParticleParams p;
  p.kinetics = false;
  p.radiation = false;
  const SingleParticleState s0{300.0, 0.0, kM0, 0.0};
  const double hA = p.h * kArea, Tb = p.T_bed;
  std::vector<double> targets{400, 600, 800, 1000, 1100, 1170}, times;
  for (double T : targets)
    times.push_back(s0.mB / hA * ((1500 + Tb) * std::log((Tb - s0.T) / (Tb - T)) - (T - s0.T)));
  const auto sol = SingleParticleReference(p, s0).solve(times.back(), times);
  EXPECT_TRUE(std::isnan(sol.plateauStart));  // dry: no plateau
  for (std::size_t i = 0; i < targets.size(); ++i)
    EXPECT_NEAR((sol.samples[i].T - targets[i]) / (Tb - s0.T), 0.0, 1e-8) << "T " << targets[i];
}

// Radiation plus c_B(T): dry biomass without kinetics obeys mB c_B(T) dT/dt = A (h + h_rad)(T_bed - T),
// so t(T) = integral of mB c_B / (A (h + h_rad)(T_bed - T)) dT, evaluated here by Simpson's rule
// with 2e5 panels (error ~1e-14 relative) using h_rad written out again from the paper.
// Tolerance 1e-8 of (T_bed - T0) on T at those times.
TEST(SingleParticleReference, RadiationMatchesQuadrature) {
  for (double Tb : {673.0, 1173.0}) {
    SingleParticleParams p;
    p.T_bed = Tb;
    p.kinetics = false;
    const SingleParticleState s0{300.0, 0.0, kM0, 0.0};
    const double eb = bedEmissivity(0.9, 0.667), es = 0.8, sigma = 5.670e-8;
    auto dtdT = [&](double T) {
      const double hr = sigma / (1 / eb + 1 / es - 1) * (Tb + T) * (Tb * Tb + T * T);
      return s0.mB * (1500 + T) / (kArea * (550.0 + hr) * (Tb - T));
    };
    std::vector<double> targets{350, 0.5 * (300 + Tb), Tb - 20}, times;
    for (double T : targets) {
      const int n = 200000;
      const double dx = (T - s0.T) / n;
      double s = dtdT(s0.T) + dtdT(T);
      for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * dtdT(s0.T + i * dx);
      times.push_back(s * dx / 3);
    }
    const auto sol = SingleParticleReference(p, s0).solve(times.back(), times);
    for (std::size_t i = 0; i < targets.size(); ++i)
      EXPECT_NEAR((sol.samples[i].T - targets[i]) / (Tb - s0.T), 0.0, 1e-8) << "Tb " << Tb << " T " << targets[i];
  }
}

// Isothermal pyrolysis: a dry particle at T0 = T_bed receives no heat (Q = 0 exactly) and, with
// dh_devol = 0, consumes none, so T stays at T_bed and mB = mB0 exp(-k t),
// mC = (k_C/k) mB0 (1 - exp(-k t)), mGas = ((k_T + k_G)/k) mB0 (1 - exp(-k t)), with the rates
// written out again here. Tolerance 1e-8 relative (abs 1e-12 mB0 where mB is tiny).
TEST(SingleParticleReference, IsothermalKinetics) {
  for (double Tb : {673.0, 773.0, 1173.0}) {
    SingleParticleParams p;
    p.T_bed = Tb;
    p.dh_devol = 0.0;
    const SingleParticleState s0{Tb, 0.0, kM0, 0.0};
    const double RT = 8.314 * Tb;
    const double kc = 1.08e7 * std::exp(-121e3 / RT), kt = 2.0e8 * std::exp(-133e3 / RT),
                 kg = 1.3e8 * std::exp(-140e3 / RT), k = kc + kt + kg;
    std::vector<double> times;
    for (int i = 1; i <= 10; ++i) times.push_back(0.6 * i / k);  // up to 6 e-folds
    const auto sol = SingleParticleReference(p, s0).solve(times.back(), times);
    for (const auto& s : sol.samples) {
      const double e = std::exp(-k * s.t);
      EXPECT_EQ(s.T, Tb);
      EXPECT_NEAR(s.mB, s0.mB * e, 1e-8 * s0.mB * e + 1e-12 * s0.mB) << "Tb " << Tb << " t " << s.t;
      EXPECT_NEAR(s.mC, s0.mB * kc / k * (1 - e), 1e-8 * s0.mB * kc / k) << "Tb " << Tb << " t " << s.t;
      EXPECT_NEAR(s.mGas, s0.mB * (kt + kg) / k * (1 - e), 1e-8 * s0.mB) << "Tb " << Tb << " t " << s.t;
    }
  }
}

// Full default model, 1173 K: mass balance mB + mC + mGas = mB0 (Runge-Kutta steps conserve
// linear invariants: tolerance 1e-12 relative, round-off); moisture never rises and is exactly 0
// after the plateau; T = T_vap exactly on the plateau and T <= T_bed throughout.
TEST(SingleParticleReference, MassConservationAndPlateauStructure) {
  const SingleParticleParams p;
  const auto s0 = wetParticle();
  std::vector<double> times;
  for (int i = 0; i <= 1000; ++i) times.push_back(0.01 * i);
  const auto sol = SingleParticleReference(p, s0).solve(10.0, times);
  ASSERT_FALSE(std::isnan(sol.plateauStart));
  ASSERT_FALSE(std::isnan(sol.plateauEnd));
  double mMprev = s0.mM;
  for (const auto& s : sol.samples) {
    EXPECT_NEAR(s.mB + s.mC + s.mGas, s0.mB, 1e-12 * s0.mB) << "t " << s.t;
    EXPECT_LE(s.mM, mMprev);
    mMprev = s.mM;
    EXPECT_LE(s.T, p.T_bed + 1e-7);  // the approach to T_bed may overshoot by the tolerance
    if (s.t < sol.plateauStart) {
      EXPECT_LT(s.T, p.T_vap);
      EXPECT_EQ(s.mM, s0.mM);
    } else if (s.t < sol.plateauEnd) {
      EXPECT_EQ(s.T, p.T_vap);
      EXPECT_TRUE(s.plateau);
    } else {
      EXPECT_EQ(s.mM, 0.0);
      EXPECT_FALSE(s.plateau);
    }
  }
  // Long after the run the biomass is gone and T has reached T_bed.
  EXPECT_LT(sol.final.mB, 1e-10 * s0.mB);
  EXPECT_NEAR(sol.final.T, p.T_bed, 1e-6);
}

// Tolerance study: rtol 1e-10 (default) against rtol 1e-12 on the full model. The difference
// bounds the reference's own error: 1e-8 relative on T, the masses and the plateau times.
TEST(SingleParticleReference, ConvergedInTolerance) {
  for (double Tb : {673.0, 1173.0}) {
    SingleParticleParams a;
    a.T_bed = Tb;
    SingleParticleParams b = a;
    b.rtol = 1e-12;
    b.atolT = 1e-10;
    b.atolMassFraction = 1e-15;
    const auto s0 = wetParticle();
    std::vector<double> times;
    for (int i = 1; i <= 100; ++i) times.push_back(0.1 * i);
    const auto sa = SingleParticleReference(a, s0).solve(10.0, times);
    const auto sb = SingleParticleReference(b, s0).solve(10.0, times);
    EXPECT_NEAR(sa.plateauStart / sb.plateauStart, 1.0, 1e-8);
    EXPECT_NEAR(sa.plateauEnd / sb.plateauEnd, 1.0, 1e-8);
    for (std::size_t i = 0; i < times.size(); ++i) {
      EXPECT_NEAR(sa.samples[i].T / sb.samples[i].T, 1.0, 1e-8) << "Tb " << Tb << " t " << times[i];
      EXPECT_NEAR(sa.samples[i].mass(), sb.samples[i].mass(), 1e-8 * kM0) << "Tb " << Tb << " t " << times[i];
      EXPECT_NEAR(sa.samples[i].mC, sb.samples[i].mC, 1e-8 * kM0) << "Tb " << Tb << " t " << times[i];
    }
  }
}

// A wet particle that starts exactly at T_vap begins on the plateau; one below a bed colder than
// T_vap never reaches it; a wet particle above T_vap is rejected.
TEST(SingleParticleReference, PlateauEdgeCases) {
  SingleParticleParams p;
  const SingleParticleState atVap{p.T_vap, 0.08 * kM0, 0.92 * kM0, 0.0};
  const auto sol = SingleParticleReference(p, atVap).solve(0.1, {0.0, 0.001});
  EXPECT_EQ(sol.plateauStart, 0.0);
  EXPECT_TRUE(sol.samples[1].plateau);
  EXPECT_EQ(sol.samples[1].T, p.T_vap);
  EXPECT_LT(sol.samples[1].mM, atVap.mM);

  SingleParticleParams cold;
  cold.T_bed = 350.0;
  const auto sc = SingleParticleReference(cold, wetParticle()).solve(20.0, {20.0});
  EXPECT_TRUE(std::isnan(sc.plateauStart));
  EXPECT_NEAR(sc.samples[0].T, 350.0, 1e-6);
  EXPECT_EQ(sc.samples[0].mM, 0.08 * kM0);

  EXPECT_THROW(SingleParticleReference(p, SingleParticleState{400.0, 1e-9, 1e-8, 0.0}), std::invalid_argument);
  EXPECT_THROW(SingleParticleReference(p, wetParticle()).solve(1.0, {0.5, 0.2}), std::invalid_argument);
}

// The default cases the solver is compared against (r0 = 130 um, 1200 kg/m^3, 8 wt% moisture,
// T0 = 300 K, h = 550, eps_b from Eq. 32). Printed for information; asserted only for sanity.
TEST(SingleParticleReference, DefaultCasesPrinted) {
  for (double Tb : {1173.0, 673.0}) {
    SingleParticleParams p;
    p.T_bed = Tb;
    const auto s0 = wetParticle();
    const SingleParticleReference ref(p, s0);
    std::vector<double> times{0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0};
    const auto sol = ref.solve(10.0, times);
    const double loss = kM0 - sol.final.mass();
    const double t90 = ref.timeOfTotalMass(kM0 - 0.9 * loss, 10.0);
    std::printf("[reference] single particle T_bed = %.0f K (m0 = %.6e kg, A = %.6e m^2, eps_b = %.6f)\n", Tb, kM0,
                kArea, p.eps_b);
    std::printf("[reference]   plateau start %.9f s, end %.9f s (duration %.9f s)\n", sol.plateauStart,
                sol.plateauEnd, sol.plateauEnd - sol.plateauStart);
    std::printf("[reference]   time to 90%% of the 10 s mass loss: %.9f s\n", t90);
    std::printf("[reference]   mass ratio (mM+mB+mC)/m0 at 10 s: %.9f  (char mC/m0 %.9f, biomass mB/m0 %.3e)\n",
                sol.final.mass() / kM0, sol.final.mC / kM0, sol.final.mB / kM0);
    std::printf("[reference]   %8s %12s %12s %12s %12s %12s\n", "t [s]", "T [K]", "m/m0", "mM/m0", "mB/m0", "mC/m0");
    for (const auto& s : sol.samples)
      std::printf("[reference]   %8.3f %12.6f %12.9f %12.9f %12.9f %12.9f\n", s.t, s.T, s.mass() / kM0, s.mM / kM0,
                  s.mB / kM0, s.mC / kM0);
    EXPECT_GT(sol.plateauEnd, sol.plateauStart);
    EXPECT_GT(t90, sol.plateauEnd);
    EXPECT_LT(t90, 10.0);
  }
}

}  // namespace
}  // namespace pbpm::reference
