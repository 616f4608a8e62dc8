#pragma once
// The coupled run of bpm-run (mechanics + transport, Sect. 2.6 and 3.3): the schedule's second
// clock. Every `substeps` mechanical steps one transport step of substeps x dt_mech runs on the
// current positions and intact bonds; with shrinkage its radii, bond radii (Eq. 37) and rest
// lengths (Eq. 36: l_b = l_b0 s) go into the mechanics, which responds (bonds break by Eq. 5 and
// stop conducting). External areas are re-detected (Sect. 2.5.2) through the injected provider
// every N newly broken bonds and/or every interval of simulated time; with
// thermal.surface_update_lag = L > 0 the detection runs on a background thread while the run goes
// on and takes effect L transport steps after its trigger (the same step on every run and restart:
// the driver waits for the thread then, and a checkpoint in between stores the pending areas).
#include <cstdint>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "solver/external_area.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"
#include "solver/io/run_thermal.h"
#include "solver/io/scene_toml.h"
#include "solver/simulation.h"

namespace pbpm {

template <class T>
class CoupledTransport {
public:
  // InputError: transport step above its limit, surface updates asked without a provider, a
  // restart whose checkpoint has no transport state.
  CoupledTransport(const RunConfig& cfg, Simulation<T>& sim, const RunOptions& opt, const Checkpoint* cp);

  // After every mechanical step: a transport step when due (and the shrinkage and surface update
  // that follow it). Throws SimulationError when the local transport limit fell below its step.
  void afterStep(Simulation<T>& sim);
  // Columns and values (addTransportColumns) of a history row; downloads what it needs.
  void appendRow(std::vector<double>& row);
  std::vector<FieldRef> snapshotFields();  // TransportSnapshotFields + char_onset_time
  const TransportState* state();  // synced, for the checkpoint
  // The particle fields (temperature, species masses, porosity, radius, areas, char onset) and the
  // balances synced; the bond fields and the positions may be stale (CUDA).
  const TransportState& particles();
  bool conversionDone(double fraction);  // biomass below fraction of the initial, no moisture left
  // Biomass left / initial at the last conversionDone() (1 before the first): the progress of a
  // run that stops at the conversion criterion.
  double biomassFraction() const { return biomassFraction_; }

  double dt() const { return dt_; }
  double limit() const { return limit_.dt; }
  std::uint64_t substeps() const { return substeps_; }
  std::uint64_t surfaceUpdates() const { return surfaceUpdates_; }
  // Wall seconds the run spent on surface updates (with a lag: what the run waited for, not the
  // background detection's own time).
  double surfaceSeconds() const { return surfaceSeconds_; }
  // Transport steps run as sub-steps because the local limit fell below dt (splitFor).
  std::uint64_t splitSteps() const { return splitSteps_; }
  const TransportState& raw() const { return st_; }

private:
  void shrinkMechanics(Simulation<T>& sim);
  double runTransport(std::uint64_t split, double h);  // split steps of h; the smallest limit seen
  // 1 for a limit at or above dt; else the sub-steps that bring each to thermal.dt_fraction_of_limit
  // of it. A step that ran above its limit is undone and redone split (when undoable: after a
  // surface update, or with the last limit within 10 % of dt), and the following ones until the
  // limit is 10 % above dt again (st_.subSteps, checkpointed).
  std::uint64_t splitFor(double limit) const;
  // The areas changed since the last transport step (a surface update applied): the next step is
  // undoable. Derived from the state (the same after a restart).
  bool areasJustChanged() const;
  // When a lagged update triggered at st_.surfaceTime takes effect: the first transport step at
  // or after surfaceUpdateLag steps later.
  double lagDue() const;
  void markTriggered(const Simulation<T>& sim);  // an update's trigger: the counters of the next one
  void updateSurface(Simulation<T>& sim);
  void startSurface(Simulation<T>& sim);  // a lagged update: the detection on a background thread
  void collectSurface();                   // its areas into st_.pendingArea0 (waits for the thread)
  void applySurface();                     // st_.pendingArea0 into the transport
  bool surfacePending() const { return job_.valid() || !st_.pendingArea0.empty(); }

  const Scene& scene_;
  TransportState st_;
  TransportLimit limit_;
  double dt_ = 0;
  std::uint64_t substeps_ = 1;
  double biomassFraction_ = 1.0;
  std::unique_ptr<TransportStepper> pass_;
  std::unique_ptr<ExternalAreaProvider> areas_;
  std::vector<double> restLength0_;
  std::size_t core_ = 0;
  std::uint64_t surfaceUpdates_ = 0;
  std::uint64_t brokenTrigger_ = 0;  // newly broken bonds that trigger a surface update (0: off)
  double surfaceSeconds_ = 0;
  std::uint64_t splitSteps_ = 0;
  TransportState undo_;  // the step-written fields before an undoable step
  TransportSnapshotFields fields_;
  std::vector<double> jobRadius_;  // the radii the pending detection saw
  std::future<std::vector<double>> job_;  // last: joined before the provider it calls is destroyed
};

}  // namespace pbpm
