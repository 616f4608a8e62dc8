#pragma once
// The CUDA backend (plain C++ header: no CUDA types, so host code and tests include it with g++).
// It mirrors State<T> on the device (uploaded by the constructor and stateChanged(), downloaded by
// syncToHost()) and runs the CPU backend's step with the same law functions, the same CSR gathers
// and the same neighbour-list algorithm; docs/solver-gpu.md describes it.
#include <cstdint>
#include <memory>
#include <string>

#include "solver/backend.h"
#include "solver/scene.h"
#include "solver/state.h"

namespace pbpm {

// True when a CUDA device can be used (false on machines without a GPU or driver; never throws).
bool cudaAvailable();
// Name of device 0 ("" when none).
std::string cudaDeviceName();

// The state must outlive the backend. Throws std::runtime_error when CUDA is unavailable.
template <class T>
std::unique_ptr<Backend<T>> makeCudaBackend(State<T>& state, const Scene& scene);

// Introspection of a CUDA backend (for tests and benchmarks); nullptr-safe casts are the caller's.
struct CudaBackendInfo {
  std::uint64_t neighbourBuilds = 0;
  std::uint32_t pairs = 0;
  std::uint32_t cells = 0;
  std::uint64_t hostSyncs = 0;  // stream synchronisations done by step() so far
};
template <class T>
CudaBackendInfo cudaBackendInfo(const Backend<T>& backend);

}  // namespace pbpm
