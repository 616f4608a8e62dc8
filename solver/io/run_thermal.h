#pragma once
// The run loop of a scene without mechanics (thermal, drying, pyrolysis, shrinkage of radii, bonds
// and areas): transport steps only, no contact detection or bond mechanics (runScene calls it).
#include <optional>
#include <string>
#include <vector>

#include "solver/io/results_h5.h"
#include "solver/io/run.h"
#include "solver/io/scene_toml.h"

namespace pbpm {

// The transport step of a scene: thermal.dt, or thermal.dt_fraction_of_limit x the limit; InputError
// when dt is above the limit and the scene does not allow it.
double transportTimestep(const RunConfig& cfg, const TransportLimit& limit);

// The transport values of a history row (the columns of addTransportColumns).
void appendTransportRow(std::vector<double>& row, const TransportState& st, const TransportTotals& t, std::size_t core,
                        double limit);

// The per-particle fields of a snapshot with transport (temperature, species, char fraction,
// porosity, external area); the FieldRefs point into `st` and into this object.
struct TransportSnapshotFields {
  std::vector<double> charFraction, mass;
  std::vector<FieldRef> particle(const TransportState& st);
};

// A checkpoint's transport state into a fresh one of the same scene (InputError naming `where`
// when the sizes differ).
void restoreTransport(TransportState& st, const TransportState& saved, const std::string& where);

RunSummary runTransport(const RunOptions& opt, const RunConfig& cfg, std::optional<Checkpoint>& cp);

}  // namespace pbpm
