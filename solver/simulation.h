#pragma once
// The host driver of a run: builds the state from a scene, checks the time step against the
// critical estimate, advances with a backend, watches for blow-up, keeps the event logs.
//
//   pbpm::Scene scene = ...;                     // solver/scene.h, filled in code or by a parser
//   pbpm::Simulation<> sim(scene);               // InputError: bad scene or dt above the limit
//   pbpm::History h;
//   sim.run(10000, [&](const auto& s) { h.record(s, true); return true; }, 100);
//
// Threads: the backend uses TBB; run inside a tbb::task_arena to limit them. Results do not
// depend on the number of threads.
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

#include "solver/backend.h"
#include "solver/params.h"
#include "solver/scene.h"
#include "solver/state.h"
#include "solver/timestep_estimate.h"

namespace pbpm {

class Progress;

// The run became unstable (non-finite or exploding energy); the message says when, by how much and
// what the time step was against its limit. Programs treat it as an internal failure (exit 1).
class SimulationError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// Makes the compute backend of a run. The state, tables and scene outlive the backend. The default
// (nullptr) is the CPU backend; a program built with CUDA passes a factory that calls
// makeCudaBackend (solver/cuda/cuda_backend.h), so the solver core never links CUDA itself.
template <class T>
using BackendFactory = std::unique_ptr<Backend<T>> (*)(State<T>& state, const ModelTables<T>& tables,
                                                       const Scene& scene);
template <class T>
std::unique_ptr<Backend<T>> makeCpuBackend(State<T>& state, const ModelTables<T>& tables, const Scene& scene);

// Everything beyond State<T> that a continued run needs to go on exactly as the uninterrupted one.
struct RunLog {
  std::vector<BreakEvent> broken;
  std::vector<RemovalEvent> removed;
  double energyBudget = 0;  // J, the blow-up watch's reference (see BlowupSettings)
};

template <class T = double>
class Simulation {
public:
  // checkTimestep = false skips the critical-step check (a continued run was checked when it
  // started; its current state may estimate differently).
  explicit Simulation(const Scene& scene, BackendFactory<T> backend = nullptr, bool checkTimestep = true);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const Scene& scene() const { return scene_; }
  const ModelTables<T>& tables() const { return tables_; }
  const TimestepEstimate& timestepEstimate() const { return estimate_; }
  double dt() const { return scene_.timestep.dt; }
  double time() const { return state_.time; }
  std::uint64_t stepCount() const { return state_.step; }

  // One step; throws SimulationError on blow-up (the state is then that of the failed step).
  const StepStats& step();
  // Up to `steps` steps. observer(*this) runs after every `every` steps and after the last one; it
  // returns false to stop. A Progress (may be null) gets one unit per step and its cancel flag
  // stops the run. Returns the number of steps done.
  using Observer = std::function<bool(const Simulation&)>;
  std::uint64_t run(std::uint64_t steps, const Observer& observer = {}, std::uint64_t every = 1,
                    Progress* progress = nullptr);
  // Steps until time() reaches endTime (scene().endTime by default).
  std::uint64_t runUntil(double endTime, const Observer& observer = {}, std::uint64_t every = 1,
                         Progress* progress = nullptr);

  const StepStats& lastStep() const { return stats_; }
  Energies energies() const;
  // Force on each wall in the last step (N).
  std::vector<Vec3d> wallForces() const;
  const std::vector<BreakEvent>& breakEvents() const { return broken_; }
  const std::vector<RemovalEvent>& removalEvents() const { return removed_; }

  // The state, for outputs and for the modules that change it during a run (shrinkage changes
  // particle radii, bond radii and rest lengths; conversion changes masses). After editing, call
  // stateChanged(): it re-evaluates the forces, marks the neighbour list stale and re-bases the
  // blow-up watch on the new energy.
  const State<T>& state() const { return state_; }
  State<T>& state() { return state_; }
  void stateChanged();

  const char* backendName() const { return backend_->name(); }
  // Makes the host State current (a no-op on the CPU backend); call before reading state() when
  // the backend keeps its own copy (CUDA).
  void syncToHost() { backend_->syncToHost(); }
  // The coupled run's lean hand-over (Backend::syncGeometryToHost / geometryChanged): positions and
  // bond status to the host; radii, bond radii and rest lengths (shrinking only) back, then the
  // forces are re-evaluated as stateChanged() does, without rebuilding the neighbour list.
  void syncGeometryToHost() { backend_->syncGeometryToHost(); }
  void geometryChanged();
  // The same hand-over on the device (Backend::deviceGeometry): false when the backend has none.
  bool deviceGeometry(DeviceGeometry& g) { return backend_->deviceGeometry(g); }
  void geometryChangedOnDevice();
  // Backend::syncForRecord: the host state current but the bond loads and wall springs.
  void syncForRecord() { backend_->syncForRecord(); }

  // Continue a run: replaces the state by a checkpointed one (same particles, bonds and walls as
  // this scene; InputError naming `where` otherwise) and the event logs and energy watch by the
  // saved ones. The next step is then bit-for-bit the step the uninterrupted run did, on the CPU
  // and the CUDA backend: the neighbour list is rebuilt from the saved positions (listed pairs
  // that are not in contact carry no force and zero history, and both backends sum a particle's
  // pairs in key order), and the forces, torques and every spring history are put back exactly as
  // saved after the priming force pass (which re-evaluates them at dt = 0 and would round them
  // differently; Backend::loadsRestored).
  void restore(const State<T>& saved, const RunLog& log);
  RunLog runLog() const { return {broken_, removed_, energyBudget_}; }
  // The run's warnings (empty: none): set once the total energy first exceeded
  // blowup.energyWarnRatio x what the system can have, and once a free particle first rotated more
  // than blowup.rotationWarnPerStep in a step (the rotation watch). The run goes on, the caller
  // reports them.
  const std::string& energyWarning() const { return energyWarning_; }

private:
  void checkBlowup();
  void recordEvents();
  // After the host changed the state: forces at dt = 0, events, the energy watch re-based. The watch's
  // floor (1e-6 of energyCapacity) is re-evaluated when `capacity` (a full state change), kept on a
  // geometry hand-over (shrinkage only lowers it; the host copies of the bonds may be on the device).
  void reprime(bool capacity);
  double energyCapacity() const;
  double capacity_ = 0;  // energyCapacity() at the last full state change

  Scene scene_;
  State<T> state_;
  ModelTables<T> tables_;
  TimestepEstimate estimate_;
  std::unique_ptr<Backend<T>> backend_;
  StepStats stats_;
  std::vector<BreakEvent> broken_;
  std::vector<RemovalEvent> removed_;
  double energyBudget_ = 0;  // J: initial energy + floor + work put in so far
  std::string energyWarning_;     // the warnings below, "; "-joined
  bool energyWarned_ = false, rotationWarned_ = false;  // each warning is given once
};

// History columns (one entry per record() call), for history.csv and results.h5 /history.
struct History {
  std::vector<std::uint64_t> step;
  std::vector<double> time;                   // s
  std::vector<double> kineticEnergy;          // J, translational + rotational
  std::vector<double> rotationalEnergy;       // J
  std::vector<double> bondEnergy;             // J (NaN when not requested)
  std::vector<double> contactEnergy;          // J (NaN when not requested)
  std::vector<std::uint64_t> brokenBonds;     // cumulative
  std::vector<std::uint64_t> removedParticles;
  std::vector<std::vector<Vec3d>> wallForce;  // [record][wall], N

  // Appends the simulation's current values; elastic: also compute the elastic energies (one pass
  // over bonds and contacts).
  template <class T>
  void record(const Simulation<T>& sim, bool elastic);
  std::size_t size() const { return time.size(); }
};

}  // namespace pbpm
