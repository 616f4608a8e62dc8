#pragma once
// Shrinkage of particles and bonds, the paper's Eqs. 33-37.
//   phi(t) = phi_0 + (1 - phi_0) alpha sum_{i=M,B} (X_i0 - X_i(t))                       (33)
//   V = V_solid / (1 - phi),  r = (3 V / (4 pi))^{1/3}                                  (34, 35)
//   l_bond = l_bond,0 s,  d_bond = d_bond,0 s,  s = (r_i + r_j) / (r_i0 + r_j0)         (36, 37)
// The relative mass loss of Eq. 33 is taken on the initial particle mass (DESIGN.md): X_i = m_i/m_0,
// so sum (X_i0 - X_i) = (m_M0 + m_B0 - m_M - m_B)/m_0 goes from 0 to 1 as moisture and biomass are
// used up (biomass turned into char counts: char is the porous remainder). One solid density for
// every species: V_solid = V_0 (1 - phi_0) m/m_0. With the paper's phi_0 = 0 and alpha = 0.375 a
// fully converted particle keeping a fraction Y of its mass has r/r_0 = (Y/0.625)^{1/3}.
#include <cmath>

#include "solver/hd.h"
#include "solver/models/hd_math.h"

namespace pbpm {

struct ShrinkageParams {
  bool enabled = false;
  double alpha = 0.375;             // porosity factor (Sect. 3.1, calibrated by the paper)
  double initialPorosity = 0.0;     // phi_0 (the paper: 0)
};

// Eq. 33.
PBPM_HD double particlePorosity(const ShrinkageParams& p, double mass0, double moisture0, double biomass0,
                                double moisture, double biomass) {
  const double loss = (moisture0 + biomass0 - moisture - biomass) / mass0;
  return p.initialPorosity + (1.0 - p.initialPorosity) * p.alpha * loss;
}

// Eqs. 34-35 as a radius: r_0 ((1 - phi_0)/(1 - phi) m/m_0)^{1/3} (hdCbrt: CPU = GPU bit for bit).
PBPM_HD double shrunkRadius(const ShrinkageParams& p, double radius0, double mass0, double mass, double porosity) {
  return radius0 * hdCbrt((1.0 - p.initialPorosity) / (1.0 - porosity) * (mass / mass0));
}

// s of Eqs. 36-37.
PBPM_HD double bondShrinkFactor(double ri, double rj, double ri0, double rj0) { return (ri + rj) / (ri0 + rj0); }

}  // namespace pbpm
