#pragma once
// The interface between the host driver (Simulation) and a compute backend. A backend owns the
// working arrays of one state (neighbour list, per-interaction loads, device mirrors) and advances
// it; the host keeps State<T> as the reference copy that outputs and checkpoints read. The CPU
// backend (cpu/cpu_backend.h) works on the host state directly; a CUDA backend mirrors it and
// synchronises in syncToHost()/stateChanged().
#include <array>
#include <cstdint>
#include <vector>

#include "solver/scene.h"
#include "solver/vec3.h"

namespace pbpm {

struct BreakEvent {
  std::uint64_t step;
  double time;        // s
  std::uint32_t bond;
  std::uint8_t mode;  // BondBreak bits
  Vec3d position;     // bond midpoint, m
};

struct RemovalEvent {
  std::uint64_t step;
  double time;        // s
  std::uint32_t particle;
  Vec3d position;     // where it left the domain, m
};

// What one step produced (reused from step to step: no allocation once warm).
struct StepStats {
  double kineticEnergy = 0;     // J, translational + rotational, free particles, at the step's end
  double rotationalEnergy = 0;  // J, part of kineticEnergy
  double inputPower = 0;        // W, |power| of walls + |power| of prescribed particles + |power| of gravity
  double maxStepOverRadius = 0; // largest |v| dt / R of a free particle
  double maxRotationPerStep = 0; // rad: largest |w| dt of a free particle (the rotation watch)
  std::array<Vec3d, kMaxWalls> wallForce{};  // N, force on each wall (the reaction a load cell reads)
  std::vector<BreakEvent> broken;             // bonds broken in this step
  std::vector<RemovalEvent> removed;          // particles removed in this step
  bool neighboursRebuilt = false;
};

struct Energies {
  double translational = 0;  // J (free particles)
  double rotational = 0;     // J (free particles)
  double bond = 0;           // J, elastic, intact bonds
  double contact = 0;        // J, elastic, particle-particle and particle-wall (Hertz + Mindlin spring)
  double total() const { return translational + rotational + bond + contact; }
};

// Device addresses of a CUDA backend's geometry, for a coupled run's hand-over on the device
// (Backend::deviceGeometry): positions Vec3<P>, radii P, bond radii and rest lengths Q, bond status;
// P = double when particleDouble (else float), Q likewise with bondDouble. Valid until the next step.
struct DeviceGeometry {
  const void* position = nullptr;
  void* radius = nullptr;
  void* bondRadius = nullptr;
  void* bondRest = nullptr;
  const std::uint8_t* bondStatus = nullptr;
  bool particleDouble = true, bondDouble = true;
  std::size_t particles = 0, bonds = 0;
};

template <class T>
class Backend {
public:
  virtual ~Backend() = default;
  virtual const char* name() const = 0;
  // Forces of the current state without advancing the incremental springs: before the first step
  // and after the host changed the state. Fills out as a step does (a bond over its strength in
  // the initial state breaks here).
  virtual void prime(StepStats& out) = 0;
  // One velocity Verlet step of length dt (the state's time and step counter advance).
  virtual void step(StepStats& out) = 0;
  virtual Energies energies() = 0;
  // The host edited the state (radii, rest lengths, masses, flags): rebuild what depends on it
  // before the next prime().
  virtual void stateChanged() = 0;
  // Make the host State current (a no-op for the CPU backend).
  virtual void syncToHost() = 0;
  // Lean versions for the coupled run's hand-over (CUDA: ~25 MB instead of ~200 MB per transport
  // step on 1.3 M bonds). syncGeometryToHost: only the host's positions and bond status become
  // current (call syncToHost before reading anything else, and before a stateChanged()).
  // geometryChanged: the host changed only particle radii, bond radii and rest lengths, no radius
  // grew (shrinkage), so the neighbour list stays valid; prime() follows.
  virtual void syncGeometryToHost() { syncToHost(); }
  virtual void geometryChanged() { stateChanged(); }
  // The hand-over without the host (CUDA): deviceGeometry() fills g with the current device arrays
  // after the backend's work so far has finished, or returns false (the CPU: use the host path).
  // A transport that wrote radii, bond radii and rest lengths there calls geometryChangedOnDevice()
  // (instead of geometryChanged()): the host's copies of those three are stale until syncToHost(),
  // which then downloads them too; prime() follows.
  virtual bool deviceGeometry(DeviceGeometry& g) {
    (void)g;
    return false;
  }
  virtual void geometryChangedOnDevice() {}
  // A history row's download: the host State current except the bond loads (shear force, bending
  // and torsion moments) and the wall springs, which only snapshots and checkpoints read (CUDA:
  // ~60 % of syncToHost's bytes in double on 1.3 M bonds). Call syncToHost() before reading those.
  virtual void syncForRecord() { syncToHost(); }
  // A continued run (Simulation::restore): after prime() and syncToHost(), the host put the
  // checkpoint's forces, torques, bond springs and status, wall and contact histories back into
  // State (the priming pass re-evaluated them at dt = 0 and rounded them differently); make the
  // backend's copies those, so the next step is the one the uninterrupted run did. The contact
  // history is State::contacts as syncToHost() left it (the backend's own list), values replaced.
  // A no-op for a backend that works on the host state (CPU).
  virtual void loadsRestored() {}
};

}  // namespace pbpm
