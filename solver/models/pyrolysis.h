#pragma once
// Devolatilization of the biomass (Eqs. 20-22; Chan et al. 1985 kinetics, Table 1):
//   dm_B/dt = -(k_C + k_V + k_T) m_B,   dm_C/dt = k_C m_B,   k_x = A_x exp(-E_x / (R T)),
// B -> C (char), B -> V (primary gases; Table 1's "gas"), B -> T (tars). At a fixed temperature the
// system is linear, so it is integrated exactly over a step (DESIGN.md): m_B(t + dt) = m_B e^{-K dt},
// K = k_C + k_V + k_T, and the converted biomass splits in the ratio of the rates. This is stable
// and exact at any step for an isothermal particle; the error of a finite step comes only from
// holding T fixed over it.
#include <cmath>

#include "solver/hd.h"
#include "solver/models/hd_math.h"

namespace pbpm {

inline constexpr double kGasConstant = 8.314;  // J/(mol K), rounded as the paper does

struct PyrolysisParams {
  double charFrequency = 1.08e7, charActivation = 121e3;  // A_B->C (1/s), E_B->C (J/mol)
  double tarFrequency = 2.0e8, tarActivation = 133e3;     // A_B->T, E_B->T
  double gasFrequency = 1.3e8, gasActivation = 140e3;     // A_B->V (gas), E_B->V
  double heat = 100e3;  // Delta h_devol, J per kg of biomass consumed, endothermic (DESIGN.md)
};

struct PyrolysisRates {
  double toChar, toGas, toTar;  // 1/s
  PBPM_HD double total() const { return toChar + toGas + toTar; }
};

PBPM_HD PyrolysisRates pyrolysisRates(const PyrolysisParams& p, double T) {
  const double inv = -1.0 / (kGasConstant * T);
  return {p.charFrequency * hdExp(p.charActivation * inv), p.gasFrequency * hdExp(p.gasActivation * inv),
          p.tarFrequency * hdExp(p.tarActivation * inv)};
}

struct PyrolysisStep {
  double biomassConsumed;  // kg of B converted in the step
  double charFormed;       // kg of C formed (part of biomassConsumed)
  double volatiles;        // kg of gas + tar released (the rest)
};

// The exact step of Eqs. 20-22 at fixed T.
PBPM_HD PyrolysisStep pyrolysisStep(const PyrolysisParams& p, double biomass, double T, double dt) {
  if (!(biomass > 0)) return {0.0, 0.0, 0.0};  // converted: no rates to evaluate
  const PyrolysisRates r = pyrolysisRates(p, T);
  const double K = r.total();
  if (!(K > 0)) return {0.0, 0.0, 0.0};
  // -expm1 keeps the tiny conversions of a cold particle accurate (1 - e^{-x} for x ~ 1e-20).
  // hdExp/hdExpm1 (hd_math.h): the same bits on the CPU and the GPU, unlike std::exp.
  const double consumed = -biomass * hdExpm1(-K * dt);
  const double toChar = consumed * (r.toChar / K);
  return {consumed, toChar, consumed - toChar};
}

}  // namespace pbpm
