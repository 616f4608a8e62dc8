#pragma once
// The coupled run of bpm-run (mechanics + transport, Sect. 2.6 and 3.3): the schedule's second
// clock. Every `substeps` mechanical steps one transport step of substeps x dt_mech runs on the
// current positions and intact bonds; with shrinkage its radii, bond radii (Eq. 37) and rest
// lengths (Eq. 36: l_b = l_b0 s) go into the mechanics, which responds (bonds break by Eq. 5 and
// stop conducting). External areas are re-detected (Sect. 2.5.2) through the injected provider
// every N newly broken bonds and/or every interval of simulated time.
#include <cstdint>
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
  bool conversionDone(double fraction);  // biomass below fraction of the initial, no moisture left
  // Biomass left / initial at the last conversionDone() (1 before the first): the progress of a
  // run that stops at the conversion criterion.
  double biomassFraction() const { return biomassFraction_; }

  double dt() const { return dt_; }
  double limit() const { return limit_.dt; }
  std::uint64_t substeps() const { return substeps_; }
  std::uint64_t surfaceUpdates() const { return surfaceUpdates_; }
  double surfaceSeconds() const { return surfaceSeconds_; }
  const TransportState& raw() const { return st_; }

private:
  void shrinkMechanics(Simulation<T>& sim);
  void updateSurface(Simulation<T>& sim);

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
  TransportSnapshotFields fields_;
};

}  // namespace pbpm
