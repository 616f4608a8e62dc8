#pragma once
// Heat-limited drying, the paper's Eq. 19 as DESIGN.md reads it: no evaporation below
// T_vap = 373 K; above it the sensible heat in excess of T_vap evaporates moisture, so a particle
// stays at T_vap while moisture remains. Eq. 19 writes the excess with the moisture's own heat
// capacity (m_M c_M); taken literally, the heat stored in the wood and char above T_vap would not
// evaporate anything and a moist particle would heat past 373 K. Here the whole particle's excess
// C (T* - T_vap) (C = m c of Eq. 28) goes into evaporation, which keeps the energy balance of
// Eq. 30 exact: sensible + latent = the heat the step brought in.
#include "solver/hd.h"

namespace pbpm {

struct DryingParams {
  bool enabled = true;
  double vaporizationTemperature = 373;  // T_vap, K
  double heat = 2257e3;                   // Delta h_dry, J/kg (Table 1)
};

struct DryingStep {
  double temperature;  // K, after the step
  double evaporated;   // kg of moisture evaporated
};

// Given the temperature T* the step's heat would give without drying (heat capacity C, J/K),
// moves the excess above T_vap into evaporation of at most `moisture` kg.
PBPM_HD DryingStep dryingStep(const DryingParams& p, double moisture, double heatCapacity, double Tstar) {
  if (!p.enabled || !(moisture > 0) || !(Tstar > p.vaporizationTemperature)) return {Tstar, 0.0};
  const double excess = heatCapacity * (Tstar - p.vaporizationTemperature);  // J
  const double possible = excess / p.heat;
  if (possible <= moisture) return {p.vaporizationTemperature, possible};
  // All moisture goes; what is left heats the particle above T_vap.
  return {p.vaporizationTemperature + (excess - moisture * p.heat) / heatCapacity, moisture};
}

}  // namespace pbpm
