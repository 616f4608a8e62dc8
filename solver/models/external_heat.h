#pragma once
// External heat of a primary particle, the paper's Eq. 17, with the radiative heat-transfer
// coefficient of Eq. 31 and the bed's bulk emissivity of Eq. 32:
//   Q_ext = A_ext (h_conv + h_rad(T)) (T_bed - T)       (positive into the particle),
//   h_rad = sigma (T_b + T)(T_b^2 + T^2) / (1/eps_b + 1/eps_s - 1),
//   eps_b = sqrt(x (x + 2)) - x,  x = e_p / ((1 - e_p) B).
// Eq. 17 as printed reads A (h + h_rad)(T_part - T_env), which would cool a particle in a hotter
// bed; the sign here is the physical one (heat flows from the bed into the colder particle).
// A_ext is the particle's external area (Sect. 2.5.2); it is zero inside the pellet.
#include <cmath>

#include "solver/hd.h"

namespace pbpm {

inline constexpr double kStefanBoltzmann = 5.670e-8;  // W/(m^2 K^4), the paper's value (Sect. 2.5.1)

struct ExternalHeatParams {
  double bedTemperature = 1173;  // T_bed = T_env = T_b, K
  double convection = 550;       // h_conv, W/(m^2 K) (the paper: 450 or 550, Sect. 2.5)
  bool radiation = true;
  double emissivityBed = 0.9;    // eps_b (the paper states 0.9; Eq. 32 gives 0.965, see bulkEmissivity)
  double emissivitySurface = 0.8;  // eps_s: carbon (Sect. 2.5.1)
};

// Eq. 32 (Eriksson & Golriz 2005): the bulk emissivity of a bed of particles of emissivity e_p
// with back-scatter fraction B. e_p = 0.9, B = 0.667 give 0.9647.
inline double bulkEmissivity(double particleEmissivity, double backScatter) {
  const double x = particleEmissivity / ((1.0 - particleEmissivity) * backScatter);
  return std::sqrt(x * (x + 2.0)) - x;
}

// h_rad of Eq. 31 at particle temperature T, W/(m^2 K); 0 with radiation off.
PBPM_HD double radiativeHtc(const ExternalHeatParams& p, double T) {
  if (!p.radiation) return 0.0;
  const double Tb = p.bedTemperature;
  return kStefanBoltzmann * (Tb + T) * (Tb * Tb + T * T) /
         (1.0 / p.emissivityBed + 1.0 / p.emissivitySurface - 1.0);
}

// Total heat-transfer coefficient h_conv + h_rad(T), W/(m^2 K).
PBPM_HD double externalHtc(const ExternalHeatParams& p, double T) { return p.convection + radiativeHtc(p, T); }

// Q_ext of Eq. 17, W (into the particle).
PBPM_HD double externalHeat(const ExternalHeatParams& p, double area, double T) {
  return area * externalHtc(p, T) * (p.bedTemperature - T);
}

}  // namespace pbpm
