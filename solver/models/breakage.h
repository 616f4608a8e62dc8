#pragma once
// Bond breakage, the paper's Eq. 5:
//   sigma = F_n / A + |M_t| R_b / I  > sigma_max   (F_n signed, negative in compression), or
//   tau   = |F_t| / A + |M_n| R_b / J > tau_max,
// with R_b the bond radius (the outer fibre of the cross-section). A bond that meets either
// criterion is broken in the step where it does: its loads of that step are not applied.
#include <cstdint>

#include "solver/models/bond.h"

namespace pbpm {

// Why a bond stopped acting; a bit set, so "both criteria at once" is representable.
enum BondBreak : std::uint8_t {
  kBondIntact = 0,
  kBondBrokeNormal = 1,     // sigma criterion
  kBondBrokeShear = 2,      // tau criterion
  kBondParticleRemoved = 4  // an end left the domain
};

template <class T>
struct BondStress {
  T normal;  // sigma_n, Pa (signed)
  T shear;   // tau_n, Pa
};

template <class T>
PBPM_HD BondStress<T> bondStress(T radius, T normalForce, const BondHistory<T>& h) {
  // 1/A = 1/(pi R^2), R/I = 4/(pi R^3), R/J = 2/(pi R^3): one division.
  using std::fabs;  // unqualified below: SIMD packs bring their own (solver/cpu/simd.h)
  const T invArea = T(1) / (T(3.14159265358979323846) * radius * radius);
  const T rOverJ = T(2) * invArea / radius;
  return {normalForce * invArea + norm(h.bendingMoment) * (T(2) * rOverJ),
          norm(h.shearForce) * invArea + fabs(h.torsionMoment) * rOverJ};
}

// kBondIntact, or the criteria of Eq. 5 that the stress exceeds.
template <class T>
PBPM_HD std::uint8_t bondBreakage(const BondParams<T>& p, const BondStress<T>& s) {
  std::uint8_t mode = kBondIntact;
  if (s.normal > p.normalStrength) mode |= kBondBrokeNormal;
  if (s.shear > p.shearStrength) mode |= kBondBrokeShear;
  return mode;
}

}  // namespace pbpm
