// Reference solution for ONE lumped particle that heats, dries and pyrolyses in a hot bed.
//
// Independent of the solver: only the standard library is used, nothing of solver/ is included.
// Validation tests compare the bonded-particle solver against this ODE integrated to ~1e-10.
//
// Model (paper's Table 1 defaults)
//   State: temperature T [K], moisture mM, biomass mB, char mC [kg]; mGas [kg] is the gas + tar
//   released so far (kept only to check mass conservation: mB + mC + mGas = mB0 + mC0 + mGas0).
//   Heat capacity  C = mM c_M + mB c_B(T) + mC c_C(T),
//     c_B = 1500 + T, c_C = 420 + 2.09 T - 6.85e-4 T^2, c_M = 4200 J/kg/K
//     (option constantHeatCapacity: one c for all three species).
//   Kinetics  k_i = A_i exp(-E_i / (R T)), i = C (char), T (tar), G (gas), R = 8.314;
//     dmB/dt = -(k_C + k_T + k_G) mB,  dmC/dt = k_C mB,  dmGas/dt = (k_T + k_G) mB (gas+tar leave).
//     (option kinetics = false: all rates zero.)
//   External heat  Q = A (h + h_rad(T)) (T_bed - T),
//     h_rad = sigma / (1/eps_b + 1/eps_s - 1) (T_bed + T)(T_bed^2 + T^2)  (option radiation off);
//     the default eps_b is the paper's Eq. 32, bedEmissivity(e_p = 0.9, B = 0.667).
//   Energy  C dT/dt = Q - dh_devol k mB   (k = k_C + k_T + k_G, dh_devol per kg biomass consumed).
//
// Drying (heat-limited, treated as a separate phase with event location)
//   * Heating phase: dmM/dt = 0 and T follows the energy equation.
//   * The step on which T crosses T_vap (while mM > 0) is cut at the crossing: the crossing time is
//     found by bisection on tau in (0, h], each trial state being a FRESH Dormand-Prince step of
//     length tau from the start of the step (no interpolation error), until the bracket is below
//     ~1e-13 s. T is then set to exactly T_vap and the plateau phase starts.
//   * Plateau phase: T = T_vap is held fixed (dT/dt = 0) and all the net heat goes into
//     evaporation, dmM/dt = -(Q(T_vap) - dh_devol k(T_vap) mB) / dh_dry; mB, mC, mGas follow the
//     kinetics at T_vap. The plateau ends when mM reaches 0 (located the same way, then mM := 0),
//     after which the heating phase resumes from T_vap. Should the net heat become <= 0 during the
//     plateau (not possible with the default model, where it only grows as mB decays) the
//     evaporation stops (located the same way) and T follows the energy equation again; a later
//     upward crossing of T_vap starts a new plateau.
//   * Moisture leaves only through the plateau. A particle starting wet above T_vap is rejected
//     (std::invalid_argument); one starting wet exactly at T_vap with positive net heat starts on
//     the plateau at t = 0.
//
// Integration: adaptive embedded Dormand-Prince 5(4) (local extrapolation, 5th-order solution
// propagated), mixed error test |err_i| <= atol_i + rtol max(|y_i|, |y_i,new|) in the RMS norm,
// rtol = 1e-10 by default, atol_T = 1e-8 K, atol for masses = 1e-13 x the initial total mass.
// Output times are hit exactly by shortening the step that would pass them (no dense output).
// Linear invariants (the mass balance) are preserved by every Runge-Kutta step up to round-off.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <vector>

namespace pbpm::reference {

// Paper's Eq. 32: effective bed emissivity from the particle emissivity e_p and the factor B.
inline double bedEmissivity(double e_p = 0.9, double B = 0.667) {
  const double x = e_p / ((1.0 - e_p) * B);
  return std::sqrt(x * (x + 2.0)) - x;
}

struct SingleParticleParams {
  // Surroundings
  double T_bed = 1173.0;                                   // K
  double h = 550.0;                                        // W/m^2/K, convective
  double area = 4.0 * 3.14159265358979323846 * 130e-6 * 130e-6;  // m^2 (sphere r0 = 130 um)
  bool radiation = true;
  double sigma = 5.670e-8;                                 // W/m^2/K^4
  double eps_s = 0.8;                                      // particle surface emissivity
  double eps_b = bedEmissivity(0.9, 0.667);                // bed emissivity (Eq. 32)
  // Heat capacities
  double c_M = 4200.0;                                     // J/kg/K
  bool constantHeatCapacity = false;                       // true: c_const for every species
  double c_const = 1500.0;
  // Kinetics
  bool kinetics = true;
  double R_gas = 8.314;
  double A_C = 1.08e7, E_C = 121e3;                        // biomass -> char
  double A_T = 2.0e8, E_T = 133e3;                         // biomass -> tar
  double A_G = 1.3e8, E_G = 140e3;                         // biomass -> gas
  double dh_devol = 100e3;                                 // J/kg biomass consumed (endothermic)
  // Drying
  double T_vap = 373.0;                                    // K
  double dh_dry = 2257e3;                                  // J/kg
  // Integrator
  double rtol = 1e-10;
  double atolT = 1e-8;                                     // K
  double atolMassFraction = 1e-13;                         // x initial total mass
};

struct SingleParticleState {
  double T = 300.0, mM = 0.0, mB = 0.0, mC = 0.0;
};

// Sphere of radius r0 and solid density rho with moisture content wMoist (wet basis, 0..1):
// mM0 = wMoist m0, mB0 = (1 - wMoist) m0, no char, m0 = rho 4/3 pi r0^3.
inline SingleParticleState wetSphere(double r0, double rho, double wMoist, double T0) {
  const double m0 = rho * 4.0 / 3.0 * 3.14159265358979323846 * r0 * r0 * r0;
  return {T0, wMoist * m0, (1.0 - wMoist) * m0, 0.0};
}

struct SingleParticleSample {
  double t = 0, T = 0, mM = 0, mB = 0, mC = 0;
  double mGas = 0;        // gas + tar released since t = 0
  bool plateau = false;   // on the drying plateau at this time
  double mass() const { return mM + mB + mC; }
};

struct SingleParticleSolution {
  std::vector<SingleParticleSample> samples;  // one per requested output time, in that order
  double plateauStart = std::numeric_limits<double>::quiet_NaN();  // first time T reached T_vap
  double plateauEnd = std::numeric_limits<double>::quiet_NaN();    // time mM reached 0
  double massTargetTime = std::numeric_limits<double>::quiet_NaN(); // see timeOfTotalMass
  SingleParticleSample final;                 // state at tEnd
  long acceptedSteps = 0, rejectedSteps = 0;
};

class SingleParticleReference {
 public:
  SingleParticleReference(const SingleParticleParams& p, const SingleParticleState& s0) : p_(p), s0_(s0) {
    if (!(s0.T > 0) || s0.mM < 0 || s0.mB < 0 || s0.mC < 0 || !(s0.mM + s0.mB + s0.mC > 0))
      throw std::invalid_argument("SingleParticleReference: bad initial state");
    if (s0.mM > 0 && s0.T > p.T_vap)
      throw std::invalid_argument("SingleParticleReference: wet particle above T_vap");
    if (!(p.rtol > 0) || !(p.atolT > 0) || !(p.atolMassFraction > 0) || !(p.area > 0) || p.h < 0 ||
        !(p.dh_dry > 0))
      throw std::invalid_argument("SingleParticleReference: bad parameters");
  }

  // Samples at the requested times (ascending, in [0, tEnd]); plateau start/end times.
  SingleParticleSolution solve(double tEnd, std::vector<double> outputTimes) const {
    return run(tEnd, outputTimes, -1.0);
  }

  // First time the total mass mM + mB + mC falls to massTarget (NaN if not before tEnd).
  double timeOfTotalMass(double massTarget, double tEnd) const {
    return run(tEnd, {}, massTarget).massTargetTime;
  }

  // ---- model functions (public so tests can evaluate them) ----
  double rateC(double T) const { return p_.kinetics ? p_.A_C * std::exp(-p_.E_C / (p_.R_gas * T)) : 0.0; }
  double rateT(double T) const { return p_.kinetics ? p_.A_T * std::exp(-p_.E_T / (p_.R_gas * T)) : 0.0; }
  double rateG(double T) const { return p_.kinetics ? p_.A_G * std::exp(-p_.E_G / (p_.R_gas * T)) : 0.0; }
  double cB(double T) const { return p_.constantHeatCapacity ? p_.c_const : 1500.0 + T; }
  double cC(double T) const {
    return p_.constantHeatCapacity ? p_.c_const : 420.0 + 2.09 * T - 6.85e-4 * T * T;
  }
  double cM() const { return p_.constantHeatCapacity ? p_.c_const : p_.c_M; }
  double hRad(double T) const {
    if (!p_.radiation) return 0.0;
    const double Tb = p_.T_bed;
    return p_.sigma / (1.0 / p_.eps_b + 1.0 / p_.eps_s - 1.0) * (Tb + T) * (Tb * Tb + T * T);
  }
  double heatInput(double T) const { return p_.area * (p_.h + hRad(T)) * (p_.T_bed - T); }
  const SingleParticleParams& params() const { return p_; }

 private:
  using Vec = std::array<double, 5>;  // T, mM, mB, mC, mGas
  enum class Phase { Heating, Plateau };
  static constexpr int iT = 0, iM = 1, iB = 2, iC = 3, iG = 4;

  double netHeat(double T, double mB) const {
    return heatInput(T) - p_.dh_devol * (rateC(T) + rateT(T) + rateG(T)) * mB;
  }

  Vec rhs(const Vec& y, Phase ph) const {
    const double T = ph == Phase::Plateau ? p_.T_vap : y[iT];
    const double kc = rateC(T), kt = rateT(T), kg = rateG(T), k = kc + kt + kg;
    const double mB = y[iB];
    const double net = heatInput(T) - p_.dh_devol * k * mB;
    Vec d{};
    if (ph == Phase::Plateau) {
      d[iT] = 0.0;
      d[iM] = -net / p_.dh_dry;
    } else {
      const double C = y[iM] * cM() + mB * cB(T) + y[iC] * cC(T);
      d[iT] = net / C;
      d[iM] = 0.0;
    }
    d[iB] = -k * mB;
    d[iC] = kc * mB;
    d[iG] = (kt + kg) * mB;
    return d;
  }

  struct Step {
    Vec y;
    double err;
  };

  // One Dormand-Prince 5(4) step of length hs from y; returns the 5th-order state and the RMS
  // error norm of the embedded estimate.
  Step dpStep(const Vec& y, double hs, Phase ph, const Vec& atol) const {
    static constexpr double a21 = 1.0 / 5;
    static constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
    static constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
    static constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                            a54 = -212.0 / 729;
    static constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247,
                            a64 = 49.0 / 176, a65 = -5103.0 / 18656;
    static constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192,
                            b5 = -2187.0 / 6784, b6 = 11.0 / 84;
    static constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920,
                            e5 = -17253.0 / 339200, e6 = 22.0 / 525, e7 = -1.0 / 40;
    const int n = 5;
    Vec k1 = rhs(y, ph), k2, k3, k4, k5, k6, k7, t;
    for (int i = 0; i < n; ++i) t[i] = y[i] + hs * a21 * k1[i];
    k2 = rhs(t, ph);
    for (int i = 0; i < n; ++i) t[i] = y[i] + hs * (a31 * k1[i] + a32 * k2[i]);
    k3 = rhs(t, ph);
    for (int i = 0; i < n; ++i) t[i] = y[i] + hs * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
    k4 = rhs(t, ph);
    for (int i = 0; i < n; ++i)
      t[i] = y[i] + hs * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
    k5 = rhs(t, ph);
    for (int i = 0; i < n; ++i)
      t[i] = y[i] + hs * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
    k6 = rhs(t, ph);
    Vec y5;
    for (int i = 0; i < n; ++i)
      y5[i] = y[i] + hs * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
    if (ph == Phase::Plateau) y5[iT] = p_.T_vap;
    k7 = rhs(y5, ph);
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const double e =
          hs * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
      const double sc = atol[i] + p_.rtol * std::max(std::abs(y[i]), std::abs(y5[i]));
      sum += (e / sc) * (e / sc);
    }
    return {y5, std::sqrt(sum / n)};
  }

  // Smallest tau in (0, hs] with g(state after a fresh step of length tau) <= 0, given g > 0 at
  // tau = 0 and g <= 0 at tau = hs. Bisection to ~1e-13 s (or until the bracket stops shrinking).
  double locate(const Vec& y, double hs, Phase ph, const Vec& atol,
                const std::function<double(const Vec&)>& g) const {
    double lo = 0.0, hi = hs;
    for (int it = 0; it < 200 && hi - lo > 1e-13; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      if (g(dpStep(y, mid, ph, atol).y) <= 0.0)
        hi = mid;
      else
        lo = mid;
    }
    return hi;
  }

  SingleParticleSolution run(double tEnd, const std::vector<double>& outputTimes, double massTarget) const {
    if (!(tEnd >= 0)) throw std::invalid_argument("SingleParticleReference: tEnd < 0");
    for (std::size_t i = 0; i < outputTimes.size(); ++i) {
      if (outputTimes[i] < 0 || outputTimes[i] > tEnd || (i > 0 && outputTimes[i] < outputTimes[i - 1]))
        throw std::invalid_argument("SingleParticleReference: output times must ascend in [0, tEnd]");
    }
    SingleParticleSolution sol;
    const double m0 = s0_.mM + s0_.mB + s0_.mC;
    const double am = p_.atolMassFraction * m0;
    const Vec atol{p_.atolT, am, am, am, am};
    Vec y{s0_.T, s0_.mM, s0_.mB, s0_.mC, 0.0};
    Phase ph = Phase::Heating;
    if (y[iM] > 0 && y[iT] == p_.T_vap && netHeat(p_.T_vap, y[iB]) > 0) {
      ph = Phase::Plateau;
      sol.plateauStart = 0.0;
    }
    const bool wantMass = massTarget >= 0;
    auto massOf = [](const Vec& v) { return v[iM] + v[iB] + v[iC]; };
    if (wantMass && massOf(y) <= massTarget) sol.massTargetTime = 0.0;

    auto sample = [&](double t) {
      SingleParticleSample s;
      s.t = t;
      s.T = y[iT];
      s.mM = y[iM];
      s.mB = y[iB];
      s.mC = y[iC];
      s.mGas = y[iG];
      s.plateau = ph == Phase::Plateau;
      return s;
    };

    std::size_t next = 0;
    double t = 0.0;
    while (next < outputTimes.size() && outputTimes[next] <= t) sol.samples.push_back(sample(t)), ++next;
    double hs = std::max(1e-6 * tEnd, 1e-12);
    bool stop = false;
    while (t < tEnd && !stop) {
      const double tTarget = next < outputTimes.size() ? std::min(outputTimes[next], tEnd) : tEnd;
      bool truncated = false;
      double hTry = hs;
      if (t + hTry >= tTarget) {
        hTry = tTarget - t;
        truncated = true;
      }
      if (hTry < 1e-15 * std::max(1.0, t) && !truncated)
        throw std::runtime_error("SingleParticleReference: step size underflow");
      const Step st = dpStep(y, hTry, ph, atol);
      if (!(st.err <= 1.0)) {  // also catches NaN
        ++sol.rejectedSteps;
        const double fac = std::isfinite(st.err) ? std::max(0.2, 0.9 * std::pow(st.err, -0.2)) : 0.2;
        hs = hTry * std::min(1.0, fac);
        continue;
      }
      ++sol.acceptedSteps;
      // Events of the phase on this step.
      double tau = hTry;
      Vec yNew = st.y;
      Phase phNew = ph;
      enum { None, EnterPlateau, DryOut, NetHeatLost } ev = None;
      if (ph == Phase::Heating) {
        if (y[iM] > 0 && y[iT] < p_.T_vap && st.y[iT] >= p_.T_vap) {
          tau = locate(y, hTry, ph, atol, [&](const Vec& v) { return p_.T_vap - v[iT]; });
          ev = EnterPlateau;
        }
      } else {
        if (st.y[iM] <= 0) {
          tau = locate(y, hTry, ph, atol, [](const Vec& v) { return v[iM]; });
          ev = DryOut;
        }
        if (netHeat(p_.T_vap, st.y[iB]) <= 0) {
          const double tau2 =
              locate(y, hTry, ph, atol, [&](const Vec& v) { return netHeat(p_.T_vap, v[iB]); });
          if (ev == None || tau2 < tau) tau = tau2, ev = NetHeatLost;
        }
      }
      if (ev != None) {
        yNew = dpStep(y, tau, ph, atol).y;
        if (ev == EnterPlateau) {
          yNew[iT] = p_.T_vap;
          phNew = netHeat(p_.T_vap, yNew[iB]) > 0 ? Phase::Plateau : Phase::Heating;
          if (phNew == Phase::Plateau && std::isnan(sol.plateauStart)) sol.plateauStart = t + tau;
        } else if (ev == DryOut) {
          yNew[iM] = 0.0;
          phNew = Phase::Heating;
          sol.plateauEnd = t + tau;
        } else {
          yNew[iT] = p_.T_vap;
          phNew = Phase::Heating;
        }
      }
      // Mass-target event (does not change the dynamics) on the part of the step taken.
      if (wantMass && std::isnan(sol.massTargetTime) && massOf(y) > massTarget && massOf(yNew) <= massTarget) {
        const double taum =
            locate(y, tau, ph, atol, [&](const Vec& v) { return massOf(v) - massTarget; });
        sol.massTargetTime = t + taum;
        stop = true;
      }
      const double tOld = t;
      t = (truncated && tau == hTry) ? tTarget : tOld + tau;
      y = yNew;
      ph = phNew;
      while (next < outputTimes.size() && outputTimes[next] <= t) sol.samples.push_back(sample(outputTimes[next])), ++next;
      // Step-size proposal from this step's error (not shrunk by output/event truncation).
      const double fac = st.err > 0 ? std::clamp(0.9 * std::pow(st.err, -0.2), 0.2, 5.0) : 5.0;
      const double hProp = hTry * fac;
      hs = truncated || ev != None ? std::max(hs, hProp) : hProp;
    }
    sol.final = sample(t);
    return sol;
  }

  SingleParticleParams p_;
  SingleParticleState s0_;
};

}  // namespace pbpm::reference
