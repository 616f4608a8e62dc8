#pragma once
// Conduction through a bond, the paper's Eq. 18: Q = k_mean A_b (T_j - T_i) / |x_j - x_i|, with
// k_mean = (k_i + k_j)/2 and A_b = pi R_b^2 the bond's current cross-section. Bonds hold no
// temperature (Sect. 2.3); the heat flow is the bond's only thermal quantity.
#include "solver/hd.h"

namespace pbpm {

// Conductance k_mean A_b / L of a bond, W/K.
PBPM_HD double bondConductance(double ki, double kj, double bondRadius, double distance) {
  return 0.5 * (ki + kj) * 3.14159265358979323846 * bondRadius * bondRadius / distance;
}

// Heat flow into particle i from particle j, W (particle j receives the negative).
PBPM_HD double bondHeatFlow(double conductance, double Ti, double Tj) { return conductance * (Tj - Ti); }

}  // namespace pbpm
