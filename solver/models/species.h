#pragma once
// Species of a primary particle and their properties (Sect. 2.3-2.4, Eqs. 12-13, 29, Table 1).
// A particle holds three masses: moisture M, biomass B (wood) and char C; its temperature is
// uniform. The heat capacity of the particle is the mass-weighted sum of the species' (Eq. 29:
// m_part c_part = m_M c_M + m_B c_B(T) + m_C c_C(T)); its conductivity is weighted between wood
// and char by their share of the dry mass (the paper neglects the influence of moisture on k,
// Sect. 2.4, so moisture does not enter the weights). Pure functions, host and device.
#include "solver/hd.h"

namespace pbpm {

// Temperature laws of Table 1 (Gronli 1996) or one constant value for every species (analytic
// checks: a conduction test wants a fixed rho c).
enum class HeatCapacityLaw : unsigned char { Table1 = 0, Constant = 1 };

struct SpeciesParams {
  HeatCapacityLaw heatCapacity = HeatCapacityLaw::Table1;
  double constantHeatCapacity = 1800;  // J/(kg K), HeatCapacityLaw::Constant only
  double moistureHeatCapacity = 4200;  // c_M, J/(kg K) (Table 1)
  double biomassConductivity = 0.184;  // k_B, W/(m K) (Table 1, Mason et al. 2016)
  double charConductivity = 0.1;       // k_C, W/(m K) (Table 1, Gupta et al. 2003)
};

// c_B(T) = 1500 + T, J/(kg K), T in K (Table 1).
PBPM_HD double biomassHeatCapacity(double T) { return 1500.0 + T; }
// c_C(T) = 420 + 2.09 T - 6.85e-4 T^2, J/(kg K) (Table 1).
PBPM_HD double charHeatCapacity(double T) { return 420.0 + 2.09 * T - 6.85e-4 * T * T; }

// m c of a particle at temperature T (J/K): Eq. 28's left-hand factor.
PBPM_HD double particleHeatCapacity(const SpeciesParams& p, double moisture, double biomass, double charMass, double T) {
  if (p.heatCapacity == HeatCapacityLaw::Constant) return (moisture + biomass + charMass) * p.constantHeatCapacity;
  return moisture * p.moistureHeatCapacity + biomass * biomassHeatCapacity(T) + charMass * charHeatCapacity(T);
}

// k of a particle (W/(m K)): wood and char weighted by their dry mass (Sect. 2.4); a particle
// without dry mass keeps the wood value.
PBPM_HD double particleConductivity(const SpeciesParams& p, double biomass, double charMass) {
  const double dry = biomass + charMass;
  if (!(dry > 0)) return p.biomassConductivity;
  return (biomass * p.biomassConductivity + charMass * p.charConductivity) / dry;
}

}  // namespace pbpm
