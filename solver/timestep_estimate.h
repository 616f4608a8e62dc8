#pragma once
// The critical time step of a whole scene, estimated before a run (models/timestep.h has the
// bound and why it is safe). Per free particle p, the mass-weighted 6x6 block
//   D_p = sum over its intact bonds of the bond element seen from p
//       + z * one contact element (sphere-sphere with an equal partner or sphere-wall, whichever is
//         stiffer), at the Hertz stiffness for an overlap of max(contactOverlapRatio R*, impact
//         overlap at contactImpactVelocity), z = contactCoordination,
// gives lambda_p = 2 lambda_max(D_p) >= w^2 of every mode touching p. The contact dashpot lowers
// the limit through the damping ratio it gives the mode, zeta = zeta_c sqrt(lambda_contact/lambda_p).
// The critical step is the smallest 2 (sqrt(1 + zeta^2) - zeta) / sqrt(lambda_p), and at most
// kMaxRotationPerStep / omega_p: omega_p the particle's spin or the angular rate of a bonded pair
// it belongs to (the rotation update is unstable above ~0.015-0.02 rad per step). The contact
// overlap is also at least the largest overlap the particle has at the start.
#include <cstdint>
#include <limits>
#include <string>

#include "solver/params.h"
#include "solver/scene.h"
#include "solver/state.h"

namespace pbpm {

inline constexpr double kMaxRotationPerStep = 0.001;  // rad (measured: tests/solver/test_hard_cases.cpp)

struct TimestepEstimate {
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  double critical = kNone;      // s: the limit a scene's dt is checked against
  double bondLimit = kNone;     // s: from the bonds alone (smallest over particles)
  double contactLimit = kNone;  // s: from the contact part alone
  double rayleigh = kNone;      // s: smallest Rayleigh time, for information only
  double rotationLimit = kNone; // s: kMaxRotationPerStep / the fastest spin (included in critical)
  double maxInitialOverlapRatio = 0;  // the largest delta / R* among the initial particle pairs
  std::int64_t particle = -1;   // the particle that sets `critical`
  std::uint32_t particleBonds = 0;
  std::string describe() const;
};

template <class T>
TimestepEstimate estimateTimestep(const State<T>& state, const ModelTables<T>& tables, const Scene& scene);

}  // namespace pbpm
