#pragma once
// One transport step of a primary particle: the energy equation (Eq. 30) with external heat
// (Eq. 17), the conducted heat of its bonds (Eq. 18, summed by the caller), drying (Eq. 19) and
// devolatilization (Eqs. 20-22), explicit in T over the step:
//   1. kinetics at T^n, exact over dt (pyrolysis.h): Delta m_B, Delta m_C;
//   2. E = (Q_int + Q_ext(T^n)) dt - Delta h_devol Delta m_B (J) heats the particle with its heat
//      capacity C(T^n) of the masses at the start of the step: T* = T^n + E / C;
//   3. drying moves the excess above T_vap into evaporation (drying.h);
//   4. masses: m_M -= evaporated, m_B -= Delta m_B, m_C += Delta m_C (Eqs. 22-23).
// The step's energy is booked into heat in (Q_ext dt), sensible (C (T^{n+1} - T^n)), latent
// (Delta h_dry x evaporated) and reaction (Delta h_devol Delta m_B): sensible + latent + reaction =
// heat in + conducted heat, exactly up to rounding. Conduction is explicit too: the step is
// stable and monotone (no new extrema) when dt <= C / (sum of bond conductances + A h), the
// limit transportStepLimit() gives and the driver checks.
#include "solver/hd.h"
#include "solver/models/drying.h"
#include "solver/models/external_heat.h"
#include "solver/models/pyrolysis.h"
#include "solver/models/species.h"

namespace pbpm {

struct ConversionLaws {
  SpeciesParams species;
  ExternalHeatParams external;
  DryingParams drying;
  PyrolysisParams pyrolysis;
  bool chemistry = true;  // devolatilization on
};

struct ParticleThermo {
  double temperature;  // K
  double moisture, biomass, charMass;  // kg
};

// What one particle's step moved (J and kg), for the energy and mass balances.
struct ConversionFlows {
  double heatIn = 0;     // J, external heat Q_ext dt
  double conducted = 0;  // J, Q_int dt (sums to zero over the pellet)
  double sensible = 0;   // J, C (T^{n+1} - T^n)
  double latent = 0;     // J, Delta h_dry x evaporated
  double reaction = 0;   // J, Delta h_devol x biomass consumed
  double evaporated = 0, volatiles = 0;  // kg that left the particle
  double heatCapacity = 0;  // J/K, the C of the step (T^n, masses at its start): for transportStepLimit
  double htc = 0;           // W/(m^2 K), h_conv + h_rad(T^n) of the step
};

PBPM_HD ParticleThermo conversionStep(const ConversionLaws& L, const ParticleThermo& s, double area, double Qint,
                                      double dt, ConversionFlows& f) {
  const double T = s.temperature;
  PyrolysisStep r{0.0, 0.0, 0.0};
  if (L.chemistry) r = pyrolysisStep(L.pyrolysis, s.biomass, T, dt);
  const double C = particleHeatCapacity(L.species, s.moisture, s.biomass, s.charMass, T);
  const double htc = externalHtc(L.external, T);
  if (!(C > 0)) {  // nothing left to hold heat (only with a zero char yield): no heat enters it
    f = ConversionFlows{};
    f.heatCapacity = C;
    f.htc = htc;
    f.reaction = L.pyrolysis.heat * r.biomassConsumed;
    f.volatiles = r.volatiles;
    return {T, s.moisture, s.biomass - r.biomassConsumed, s.charMass + r.charFormed};
  }
  // Eq. 17 as externalHeat() writes it, with the coefficient computed once (the limit needs it too).
  const double qIn = area * htc * (L.external.bedTemperature - T) * dt, qCond = Qint * dt;
  const double reaction = L.pyrolysis.heat * r.biomassConsumed;
  const DryingStep d = dryingStep(L.drying, s.moisture, C, T + (qIn + qCond - reaction) / C);
  f.heatIn = qIn;
  f.conducted = qCond;
  f.sensible = C * (d.temperature - T);
  f.latent = L.drying.heat * d.evaporated;
  f.reaction = reaction;
  f.evaporated = d.evaporated;
  f.volatiles = r.volatiles;
  f.heatCapacity = C;
  f.htc = htc;
  return {d.temperature, s.moisture - d.evaporated, s.biomass - r.biomassConsumed, s.charMass + r.charFormed};
}

// The largest stable and monotone explicit step of a particle: C / (G + A h), s. G is the sum of
// its bond conductances (W/K), h the external coefficient at the hottest temperature it can see.
PBPM_HD double transportStepLimit(double heatCapacity, double conductanceSum, double area, double htc) {
  const double g = conductanceSum + area * htc;
  return g > 0 ? heatCapacity / g : 1e300;
}

}  // namespace pbpm
