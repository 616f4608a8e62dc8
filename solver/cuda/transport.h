#pragma once
// The CUDA transport pass (plain C++ header: no CUDA types, so host code includes it with g++).
// The twin of TransportPass (solver/conversion/transport.h) on one GPU: device mirrors of the
// TransportState arrays, the same bond pass, the same particle pass over the same particle -> bond
// incidence in the same order with the same law calls, the same shrinkage; per-particle and
// per-bond fields equal the CPU's bit for bit (FMA contraction off, solver/models/hd_math.h for
// exp/expm1/cbrt). The balances are reduced on the device in a fixed order (the same on every run;
// within ~1e-15 relative of the CPU's sums). One host synchronisation per step: the step's limit.
//
// Contract: the fields live on the device; syncToHost() downloads what the steps write
// (temperature, moisture, biomass, charMass, porosity, radius, externalArea, charOnset, bondRadius,
// bondLength, the balances). stateChanged() after syncToHost() (no step in between) uploads the
// whole host state: download, edit anything, stateChanged(). stateChanged() after a step without a
// download uploads only the fields no step writes (positions when scene.thermal.mechanics is on,
// bondIntact, area0 and the other t = 0 references), since the host's copies of the others are
// stale. inputsChanged() uploads the positions and bondIntact only: what the coupled driver
// (solver/io/coupled.cpp) passes every transport step; syncToHost() does nothing while the host
// copy is current (no step since the last upload or download). Beside the CUDA mechanics the
// driver passes them on the device instead (pullGeometry: the host's positions and bondIntact stale
// until syncToHost(), which downloads them too; stateChanged() then leaves them as they are) and
// takes the shrunk geometry back there (pushGeometry). markCharOnset() runs on the device;
// syncParticlesToHost() downloads the particle fields, charOnset and the balances only.
// state.time and state.step are kept on the host every step.
#include <memory>

#include "solver/conversion/transport.h"
#include "solver/scene.h"

namespace pbpm {

// The state must outlive the stepper. Throws std::runtime_error when CUDA is unavailable.
std::unique_ptr<TransportStepper> makeCudaTransport(TransportState& state, const Scene& scene);

// Introspection (tests, benchmarks): host synchronisations done by step() so far; 0 for a stepper
// that is not the CUDA one.
std::uint64_t cudaTransportSyncs(const TransportStepper& stepper);

}  // namespace pbpm
