// Unit tests of the pure per-interaction laws in solver/models/ (analytic values, exact
// properties), independent of the backend.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "scenes.h"
#include "solver/models/bond.h"
#include "solver/models/breakage.h"
#include "solver/models/hertz_mindlin.h"
#include "solver/models/integrate.h"
#include "solver/models/timestep.h"
#include "solver/models/wall.h"
#include "solver/params.h"

namespace pbpm {
namespace {

Vec3d unit(Vec3d v) { return v / norm(v); }

TEST(FrameRotation, MapsAxisExactlyAndIsOrthogonal) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0, 1);
  for (int k = 0; k < 100; ++k) {
    const Vec3d a = unit({g(rng), g(rng), g(rng)});
    const Vec3d b = unit(a + Vec3d{g(rng), g(rng), g(rng)} * 0.3);
    const double phi = 0.2 * g(rng);
    const FrameRotation<double> r(a, b, phi);
    const Vec3d ra = r(a);
    EXPECT_NEAR(norm(ra - b), 0.0, 1e-14);
    const Vec3d u{g(rng), g(rng), g(rng)}, v{g(rng), g(rng), g(rng)};
    EXPECT_NEAR(dot(r(u), r(v)), dot(u, v), 1e-13 * norm(u) * norm(v));
    // After the a -> b part, the rest is a turn about b by 2 atan(phi/2).
    const Vec3d t = unit(tangential(rotateOnto(a, b, u), b)), rt = unit(tangential(r(u), b));
    const double angle = std::atan2(dot(cross(t, rt), b), dot(t, rt));
    EXPECT_NEAR(angle, 2 * std::atan(phi / 2), 1e-12);
  }
}

constexpr double kL = 260e-6, kRb = 50e-6;
const BondParams<double> kBond{160e6, 160e6 / 2.6, 30e6, 30e6};

TEST(BondLaw, ForceFreeAtRestAndEqualAndOpposite) {
  BondHistory<double> h{{}, {}, 0};
  const BondEnds<double> e{{0, 0, 0}, {kL, 0, 0}, {}, {}, {}, {}};
  const BondLoad<double> l = bondUpdate(kBond, kRb, kL, e, 1e-7, h);
  EXPECT_EQ(norm(l.forceJ), 0.0);
  EXPECT_EQ(norm(l.torqueI) + norm(l.torqueJ), 0.0);
}

TEST(BondLaw, RigidRotationLeavesLoadsUnchangedInTheBondFrame) {
  // Load a bond (shear, bending, torsion), then spin the pair rigidly about an axis oblique to the
  // bond by 90 degrees in 2e4 steps: the loads must turn with it, unchanged in the bond frame
  // (objectivity). The increments of a rigid motion are zero; only the frame update acts.
  BondHistory<double> h{{0, 1e-3, 2e-3}, {0, -3e-9, 1e-9}, 5e-9};
  const Vec3d omega = unit({0.3, 1.0, 0.5}) * 100.0;  // rad/s
  const int steps = 20000;
  const double dt = (3.14159265358979323846 / 2) / norm(omega) / steps;
  const Vec3d c{kL / 2, 0, 0};
  Vec3d xi{0, 0, 0}, xj{kL, 0, 0};
  const BondHistory<double> h0 = h;
  for (int k = 0; k < steps; ++k) {
    // Exact rigid rotation of the positions; velocities at mid step.
    const Vec3d ri = xi - c, rj = xj - c;
    const FrameRotation<double> step(unit(omega), unit(omega), norm(omega) * dt);  // pure rotation
    const Vec3d riNew = step(ri), rjNew = step(rj);
    const BondEnds<double> e{c + riNew, c + rjNew, (riNew - ri) / dt, (rjNew - rj) / dt, omega, omega};
    bondUpdate(kBond, kRb, kL, e, dt, h);
    xi = c + riNew, xj = c + rjNew;
  }
  // Compare in the bond's own frame: axis and a fixed body vector rotated with the pair.
  const Vec3d n = unit(xj - xi);
  const double angle = 2 * std::atan(norm(omega) * dt / 2) * steps;  // Cayley angle of the steps
  const FrameRotation<double> total(unit(omega), unit(omega), 2 * std::tan(angle / 2));
  EXPECT_NEAR(norm(total(Vec3d{1, 0, 0}) - n), 0.0, 1e-9);
  EXPECT_NEAR(norm(h.shearForce - total(h0.shearForce)), 0.0, 1e-6 * norm(h0.shearForce));
  EXPECT_NEAR(norm(h.bendingMoment - total(h0.bendingMoment)), 0.0, 1e-6 * norm(h0.bendingMoment));
  EXPECT_NEAR(h.torsionMoment, h0.torsionMoment, 1e-12 * std::fabs(h0.torsionMoment));
}

TEST(BondLaw, NormalForceFollowsTheRestLength) {
  // Total form: F_n = E A (L - l_b)/l_b for whatever l_b is now (shrinkage changes it).
  BondHistory<double> h{{}, {}, 0};
  const BondEnds<double> e{{0, 0, 0}, {kL, 0, 0}, {}, {}, {}, {}};
  const double lb = 0.9 * kL;
  const BondLoad<double> l = bondUpdate(kBond, kRb, lb, e, 0.0, h);
  EXPECT_NEAR(l.normalForce, 160e6 * test::kPi * kRb * kRb * (kL - lb) / lb, 1e-15);
  EXPECT_LT(l.forceJ.x, 0.0);  // tension pulls j back towards i
}

TEST(Breakage, Equation5CombinesNormalAndBending) {
  // sigma = F_n/A + |M_t| R/I; tau = |F_t|/A + |M_n| R/J. Take loads at 60 % + 50 % of sigma_max:
  // each alone is safe, together they break the bond.
  const double a = test::kPi * kRb * kRb, i = a * kRb * kRb / 4, j = 2 * i;
  BondHistory<double> h{{}, {0, 0.5 * 30e6 * i / kRb, 0}, 0};
  BondStress<double> s = bondStress(kRb, 0.6 * 30e6 * a, h);
  EXPECT_NEAR(s.normal / 30e6, 1.1, 1e-12);
  EXPECT_EQ(bondBreakage(kBond, s), kBondBrokeNormal);
  // Compression does not break by itself.
  s = bondStress(kRb, -5 * 30e6 * a, BondHistory<double>{{}, {}, 0});
  EXPECT_EQ(bondBreakage(kBond, s), kBondIntact);
  // Shear plus torsion.
  h = {{0, 0.7 * 30e6 * a, 0}, {}, 0.4 * 30e6 * j / kRb};
  s = bondStress(kRb, 0.0, h);
  EXPECT_NEAR(s.shear / 30e6, 1.1, 1e-12);
  EXPECT_EQ(bondBreakage(kBond, s), kBondBrokeShear);
}

TEST(ContactParams, EffectiveModuliOfTwoEqualMaterials) {
  const ParticleMaterial m{"m", 1200, 160e6, 0.3};
  const ContactParams<double> c = makeContactParams<double>(m, m, ContactLaw{});
  EXPECT_NEAR(c.effModulus, 160e6 / (2 * (1 - 0.09)), 1e-6);
  EXPECT_NEAR(c.effShearModulus, 160e6 / (4 * (2 - 0.3) * (1 + 0.3)), 1e-6);
  EXPECT_NEAR(restitutionBeta(0.5), std::log(0.5) / std::sqrt(std::log(0.5) * std::log(0.5) + test::kPi * test::kPi), 1e-15);
  EXPECT_EQ(restitutionBeta(1.0), 0.0);
}

TEST(HertzMindlin, StaticForceCoulombLimitAndRolling) {
  const ParticleMaterial m{"m", 1200, 160e6, 0.3};
  ContactLaw law;
  law.friction = 0.3;
  law.rollingFriction = 0.1;
  const ContactParams<double> p = makeContactParams<double>(m, m, law);
  const double r = 130e-6, mass = test::sphereMass(), inertia = 0.4 * mass * r * r, delta = 1e-6;
  Sphere<double> a{{0, 0, 0}, {}, {}, r, mass, inertia}, b{{2 * r - delta, 0, 0}, {}, {}, r, mass, inertia};
  Vec3d shear{};
  PairLoad<double> l = sphereContact(p, a, b, 1e-8, shear);
  const double fn = 4.0 / 3.0 * p.effModulus * std::sqrt(r / 2) * std::pow(delta, 1.5);
  EXPECT_NEAR(l.forceJ.x / fn, 1.0, 1e-12);
  EXPECT_NEAR(l.normalForce / fn, 1.0, 1e-12);
  // A large tangential step slides: |F_t| = mu F_n exactly, the spring is shortened to match.
  b.v = {0, 10.0, 0};
  l = sphereContact(p, a, b, 1e-6, shear);
  EXPECT_NEAR(l.forceJ.y / (-0.3 * std::fabs(l.normalForce)), 1.0, 1e-12);
  EXPECT_NEAR(norm(shear) * 8 * p.effShearModulus * std::sqrt(r / 2 * delta), 0.3 * std::fabs(l.normalForce), 1e-12);
  // Torques of the tangential force: equal, about z, by the arms R - delta/2 (equal spheres).
  EXPECT_NEAR(l.torqueI.z, l.torqueJ.z, 1e-18);
  // Rolling: relative spin about y gives -mu_r R* |F_n| on j (unlimited at dt = 0).
  b.v = {};
  b.w = {0, 50, 0};
  shear = {};
  const Vec3d roll = rollingTorque(0.1, r / 2, fn, Vec3d{1, 0, 0}, b.w - a.w, 0.5 * inertia, 0.0);
  EXPECT_NEAR(roll.y, -0.1 * r / 2 * fn, 1e-12 * fn * r);
  // The limiter: a torque that would reverse the relative rolling within dt is cut to I* |w| / dt.
  const Vec3d tiny = rollingTorque(0.1, r / 2, fn, Vec3d{1, 0, 0}, Vec3d{0, 1e-6, 0}, 0.5 * inertia, 1e-7);
  EXPECT_NEAR(tiny.y, -0.5 * inertia * 1e-6 / 1e-7, 1e-25);
  // Separated: zero loads and the history reset.
  b.x = {3 * r, 0, 0};
  shear = {1, 1, 1};
  l = sphereContact(p, a, b, 1e-8, shear);
  EXPECT_EQ(norm(l.forceJ), 0.0);
  EXPECT_EQ(norm(shear), 0.0);
}

TEST(WallLaw, SpherePlaneUsesRAndM) {
  const ParticleMaterial m{"m", 1200, 160e6, 0.3};
  const ContactParams<double> p = makeContactParams<double>(m, m, ContactLaw{});
  const double r = 130e-6, mass = test::sphereMass(), delta = 2e-6;
  const WallPlane<double> wall{{0, 0, 0}, {0, 0, 1}, {0, 0, 0}};
  Vec3d shear{};
  const WallLoad<double> l = wallContact(p, wall, Sphere<double>{{5, 5, r - delta}, {}, {}, r, mass, 0.4 * mass * r * r}, 1e-8, shear);
  EXPECT_NEAR(l.force.z / (4.0 / 3.0 * p.effModulus * std::sqrt(r) * std::pow(delta, 1.5)), 1.0, 1e-12);
  EXPECT_NEAR(l.overlap, delta, 1e-18);
}

TEST(Timestep, PairBlockGivesTheExactModes) {
  // Two free equal particles and one bond: the bound 2 lambda_max(D) equals the highest exact mode
  // up to the bending term that the shear-rotation block adds (the true modes decouple): normal
  // 2 k_n/m, torsion 2 k_t J/(I_p), shear-rotation 2 k_s (1/m + (L/2)^2/I), bending 2 k_b/I.
  const double m = test::sphereMass(), inertia = 0.4 * m * test::kRadius * test::kRadius;
  const BondStiffness<double> k = bondStiffness(kBond, kRb, kL);
  Block6 d;
  addSpringBlock(d, {0, 0, 1}, kL / 2, k.normal, k.shear, k.torsion, k.bending, 1 / m, 1 / inertia);
  const double bound = 2 * largestEigenvalue(d);
  const double shearMode = 2 * k.shear * (1 / m + kL * kL / 4 / inertia);
  const double bending = 2 * k.bending / inertia;
  EXPECT_GE(bound, shearMode * (1 - 1e-12));
  EXPECT_LE(bound, (shearMode + bending) * (1 + 1e-12));
  EXPECT_GT(shearMode, 2 * k.normal / m);  // the shear-rotation mode is the stiffest here
  // Jacobi against a known spectrum: diag(1..6) rotated.
  Block6 q;
  for (int i = 0; i < 6; ++i) q.a[i][i] = i + 1;
  q.a[0][5] = q.a[5][0] = 0.5;
  EXPECT_NEAR(largestEigenvalue(q), 3.5 + std::sqrt(2.5 * 2.5 + 0.25), 1e-12);
  EXPECT_NEAR(leapfrogCriticalStep(4.0, 0.0), 1.0, 1e-15);
}

TEST(Integrate, ViscousDampingDecaysExponentially) {
  // Free body, F = 0, viscous c: the trapezoidal split gives v_{n+1} = v_n (1 - c dt/2)/(1 + c dt/2),
  // exp(-c dt) to O((c dt)^3) per step.
  const DampingParams<double> d{DampingKind::Viscous, 1000.0};
  Vec3d v{1, 0, 0};
  const double dt = 1e-5;
  for (int k = 0; k < 1000; ++k) {
    v = halfKick(v, Vec3d{}, 1.0, dt / 2, d, false);
    v = halfKick(v, Vec3d{}, 1.0, dt / 2, d, true);
  }
  EXPECT_NEAR(v.x / std::exp(-1000.0 * 1000 * dt), 1.0, 1e-4);
  // Local damping removes alpha of an accelerating force and adds alpha of a decelerating one.
  const DampingParams<double> local{DampingKind::Local, 0.5};
  EXPECT_NEAR(halfKick(Vec3d{1, 0, 0}, Vec3d{2, 0, 0}, 1.0, 1.0, local, false).x, 2.0, 1e-15);
  EXPECT_NEAR(halfKick(Vec3d{1, 0, 0}, Vec3d{-2, 0, 0}, 1.0, 1.0, local, false).x, -2.0, 1e-15);
}

}  // namespace
}  // namespace pbpm
