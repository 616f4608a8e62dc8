#pragma once
// Linear elastic cylindrical bond of the paper's Eqs. 1-4 (Potyondy & Cundall's parallel bond), one
// pure function per step, shared by the CPU loop and the CUDA kernel.
//
// Conventions (docs/solver.md derives them):
// - The bond joins particle i to particle j; n = (x_j - x_i)/L is its axis, L the centre distance.
// - Normal force, TOTAL form: F_n = E A (L - l_b)/l_b, signed, positive in tension; l_b is the
//   current rest length (a per-bond field that shrinkage, Eq. 36, changes during a run). A total
//   form keeps the force exact when l_b changes; Eq. 1's increment is its time derivative at fixed
//   l_b, so both agree while l_b is constant.
// - Shear force F_t, torsion M_n and bending M_t are incremental (Eqs. 2-4) with stiffnesses
//   G A/l_b, G J/l_b and E I/l_b (G = E/(2(1+nu))). They are stored in the global frame and rotated
//   with the bond every step: by the smallest rotation taking last step's axis onto the current
//   one, then about the axis by the mean spin of the two particles. A rigid-body rotation of the
//   pair therefore leaves them unchanged in the bond frame. Last step's axis is not stored: it is
//   the direction of d - (v_j - v_i) dt, the bond vector before this step's drift (the half-step
//   velocities passed in are exactly the drift's; equal to the stored axis up to rounding, and
//   24 B (float) / 48 B (double) per bond less to read and write each step).
// - Relative motion is taken at the bond midpoint c = (x_i + x_j)/2:
//     v_r = v_j - v_i - (L/2) (w_i + w_j) x m,    w_r = w_j - w_i,
//   and split into parts along and across the mid-step axis m (see the update below).
// - Loads: the force on j is F = -F_n n + F_t (on i: -F); the moment M = M_n n + M_t acts on j and
//   -M on i; F_t acting at c adds -(L/2) n x F_t to the torque of both particles. Linear and
//   angular momentum are conserved exactly.
// Time stepping: with velocity Verlet the velocities passed in are the half-step velocities, so
// v_r dt is exactly the displacement increment of the step and the incremental springs equal
// total-form springs for small rotations (energy is conserved; see tests/solver/test_lattice.cpp).
#include "solver/vec3.h"

namespace pbpm {

// Material constants of a bond, derived once on the host (makeBondParams in solver/params.h).
template <class T>
struct BondParams {
  T youngsModulus;   // E_b, Pa
  T shearModulus;    // G_b = E_b / (2 (1 + nu_b)), Pa
  T normalStrength;  // sigma_b,max of Eq. 5, Pa
  T shearStrength;   // tau_b,max of Eq. 5, Pa
};

// Cross-section of a cylinder of radius R_b: A = pi R^2, I = pi R^4 / 4, J = 2 I.
template <class T>
struct BondSection {
  T area, bendingInertia, polarInertia;
};

template <class T>
PBPM_HD BondSection<T> bondSection(T radius) {
  const T pi = T(3.14159265358979323846);
  const T r2 = radius * radius;
  const T bending = pi * r2 * r2 / T(4);
  return {pi * r2, bending, T(2) * bending};
}

// Stiffnesses of Eqs. 1-4 at rest length l_b: N/m for forces, N m/rad for moments.
template <class T>
struct BondStiffness {
  T normal, shear, torsion, bending;
};

template <class T>
PBPM_HD BondStiffness<T> bondStiffness(const BondParams<T>& p, T radius, T restLength) {
  const BondSection<T> s = bondSection(radius);
  const T e = p.youngsModulus / restLength, g = p.shearModulus / restLength;
  return {e * s.area, g * s.area, g * s.polarInertia, e * s.bendingInertia};
}

// The per-bond state that the increments accumulate in (global frame).
template <class T>
struct BondHistory {
  Vec3<T> shearForce;     // F_t on particle j, N (perpendicular to axis)
  Vec3<T> bendingMoment;  // M_t on particle j, N m (perpendicular to axis)
  T torsionMoment;        // M_n on particle j along axis, N m
};

// Positions and (half-step) velocities of the two ends.
template <class T>
struct BondEnds {
  Vec3<T> xi, xj, vi, vj, wi, wj;
};

template <class T>
struct BondLoad {
  Vec3<T> forceJ;    // on particle j; particle i gets -forceJ
  Vec3<T> torqueI;   // on particle i
  Vec3<T> torqueJ;   // on particle j
  T normalForce;     // signed F_n, positive in tension (Eq. 5 uses it)
  T length;          // current centre distance L
};

// One step of the bond law: rotates the history into the current bond frame, adds the increments
// of Eqs. 2-4 for the step dt (dt = 0 evaluates the stored state without incrementing it, used for
// the first force evaluation of a run), and returns the loads on both particles. `stretch`, when
// given, is L - l_b formed by the caller in higher precision (mixed precision: mixedBond); else
// the law forms it from its own L.
template <class T>
PBPM_HD BondLoad<T> bondUpdate(const BondParams<T>& p, T radius, T restLength, const BondEnds<T>& e, T dt,
                               BondHistory<T>& h, const T* stretch = nullptr) {
  const Vec3<T> d = e.xj - e.xi;
  const T length = norm(d);
  // Last step's axis from the ends before this step's drift (dt = 0: the current axis).
  const Vec3<T> dPrev = d - (e.vj - e.vi) * dt;
  const T lengthPrev = norm(dPrev);
  // Coincident ends (only reachable by a violent collapse) have no axis: take the other step's so
  // the loads stay finite (x if neither has one).
  const T tiny = T(1e-9) * restLength;
  const Vec3<T> nNow = d / length, nBefore = dPrev / lengthPrev;  // (both needed in the common case)
  const Vec3<T> nPrev = pick(lengthPrev > tiny, nBefore, pick(length > tiny, nNow, Vec3<T>{T(1), T(0), T(0)}));
  const Vec3<T> n = pick(length > tiny, nNow, nPrev);

  // Time-reversible frame update: the increment of the step, formed across the mid-step axis m,
  // is added half before and half after turning the stored load with the step's rotation R (axis
  // n_prev -> n, then the mean spin about the axis): F' = R (F + dF/2) + dF/2. Reversing time
  // (dF -> -dF, R -> R^-1) maps F' back to F exactly. The plain "rotate, then add the increment in
  // the new frame" (F' = R F + dF) is not reversible and pumps energy into a spinning bond (+25 %
  // in 1e6 steps at half the critical step, measured); this form keeps it bounded (docs/solver.md).
  const Vec3<T> m = (nPrev + n) / norm(nPrev + n);
  const FrameRotation<T> rotate(nPrev, n, T(0.5) * dt * dot(e.wi + e.wj, m));
  const T half = T(0.5) * length;
  const Vec3<T> vr = e.vj - e.vi - cross(e.wi + e.wj, m) * half;
  const Vec3<T> wr = e.wj - e.wi;
  const BondStiffness<T> k = bondStiffness(p, radius, restLength);
  const Vec3<T> dft = tangential(vr, m) * (T(-0.5) * k.shear * dt);
  const Vec3<T> dmt = tangential(wr, m) * (T(-0.5) * k.bending * dt);
  const Vec3<T> ft = tangential(rotate(h.shearForce + dft) + dft, n);
  const Vec3<T> mt = tangential(rotate(h.bendingMoment + dmt) + dmt, n);
  const T mn = h.torsionMoment - k.torsion * dot(wr, m) * dt;

  const T fn = k.normal * (stretch ? *stretch : length - restLength);
  h.shearForce = ft;
  h.bendingMoment = mt;
  h.torsionMoment = mn;

  const Vec3<T> moment = n * mn + mt;
  const Vec3<T> shearTorque = cross(n, ft) * (-half);
  return {ft - n * fn, shearTorque - moment, shearTorque + moment, fn, length};
}

// Mixed precision (Scene::mixedPrecision): the particles are double, the bond law runs in float on
// the ends' difference formed in double and rounded once, so the law sees the separation to float's
// relative precision whatever the coordinates' magnitude (plain float's x_j - x_i keeps only what
// the coordinates' own ulp leaves: ~1e-10 m at millimetres, against bond vibrations of nanometres).
// bondUpdate uses the ends only through x_j - x_i, which is then exactly the rounded difference.
// The normal spring's stretch L - l_b is formed in double too: L in float resolves ~1e-11 m at a
// bond length of 0.15 mm, ~1 % of a 1.5 nm vibration, and an undamped lattice then drifts by 1e-2
// of its energy in 1e5 steps (measured; 1e-6 with the double stretch, as in double). The rest
// length itself is a float: a constant offset of up to half its ulp (~1.4e-11 m at 0.28 mm), which
// preloads a bond created force-free slightly but, being constant, does not drift the energy.
struct MixedBond {
  BondEnds<float> ends;
  float stretch;  // L - l_b, m
};

// L - l_b from the double difference d and the rest length widened to double (also on the CPU's
// SIMD packs of doubles, which form several bonds' stretches at once).
template <class D>
PBPM_HD D mixedStretch(const Vec3<D>& d, const D& restLength) {
  return norm(d) - restLength;
}

PBPM_HD MixedBond mixedBond(const Vec3<double>& xi, const Vec3<double>& xj, const Vec3<double>& vi,
                            const Vec3<double>& vj, const Vec3<double>& wi, const Vec3<double>& wj,
                            float restLength) {
  const Vec3<double> d = xj - xi;
  return {{Vec3<float>{0.0f, 0.0f, 0.0f}, vec3Cast<float>(d), vec3Cast<float>(vi), vec3Cast<float>(vj),
           vec3Cast<float>(wi), vec3Cast<float>(wj)},
          float(mixedStretch(d, double(restLength)))};
}

// Elastic energy stored in the bond (J): normal spring from the total form, the incremental
// springs from their stored loads (linear springs: F^2 / 2k).
template <class T>
PBPM_HD T bondElasticEnergyOfStretch(const BondParams<T>& p, T radius, T restLength, T stretch,
                                     const BondHistory<T>& h) {
  const BondStiffness<T> k = bondStiffness(p, radius, restLength);
  return T(0.5) * (k.normal * stretch * stretch + norm2(h.shearForce) / k.shear +
                   h.torsionMoment * h.torsionMoment / k.torsion + norm2(h.bendingMoment) / k.bending);
}

// The same from the current centre distance L.
template <class T>
PBPM_HD T bondElasticEnergy(const BondParams<T>& p, T radius, T restLength, T length, const BondHistory<T>& h) {
  return bondElasticEnergyOfStretch(p, radius, restLength, length - restLength, h);
}

}  // namespace pbpm
