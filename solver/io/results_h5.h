#pragma once
// results.h5 of bpm-run (DESIGN.md "Results file" contract; docs/results.md describes every dataset)
// with its .xdmf sidecar (ParaView) and history.csv. HDF5 C API, serial: one thread at a time.
//
//   /                 attributes: format = "pelletbpm-results", format_version, units, scene (the
//                     resolved scene, TOML), scene_file, structure_file, backend, precision
//                     ("double" or "float": the solver's real type; every dataset is float64
//                     either way), complete (0/1), stop_reason
//   /history/<column> 1-D, one row per record (HistoryTable); each has a "units" attribute
//   /topology/        bond_pair (M x 2 int64), polyvertex (N int64): shared by all snapshots
//   /snapshots/NNNNNN/ attributes time, step; particles/{position, velocity, angular_velocity,
//                     force, torque, radius, mass, active}, bonds/{radius, rest_length, status,
//                     broken, shear_force, bending_moment, torsion_moment}, walls/point
//   /events/          broken_bonds/{step, time, bond, mode, position},
//                     removed_particles/{step, time, particle, position}
//   /checkpoint/      the full state in float64 (particles, bonds incl. frames and incremental loads,
//                     walls, contact pairs and tangential history, wall tangential history), its
//                     time and step, the event logs and the energy watch: enough to continue
//                     bit-for-bit on the CPU backend (a float run's state converted exactly to
//                     double: solver/state_convert.h); attributes history_rows (the /history rows
//                     written with it) and precision (the run's, as the root's)
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "solver/conversion/transport.h"
#include "solver/simulation.h"
#include "solver/state.h"

namespace pbpm {

inline constexpr int kResultsFormatVersion = 1;

// History columns, all stored as double in memory (step counts are exact below 2^53); `integer`
// columns are written as uint64.
struct HistoryTable {
  std::vector<std::string> names, units;
  std::vector<bool> integer;
  std::vector<std::vector<double>> columns;

  void add(const std::string& name, const std::string& unit, bool isInteger);
  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  int index(const std::string& name) const;  // -1 when absent
  const std::vector<double>& column(const std::string& name) const;  // throws std::out_of_range
  void truncate(std::size_t rows);
};

// The standard columns: time, step, kinetic_energy, rotational_energy, bond_energy, contact_energy,
// total_energy, energy_budget (the blow-up watch's reference: initial energy + a floor + the work
// bound put in so far), broken_bonds, removed_particles, max_particle_force, max_particle_torque,
// wall<i>_force_{x,y,z} per wall.
HistoryTable makeHistoryTable(std::size_t walls);

// The columns of a run without mechanics (thermal/conversion): time, step, mass_ratio (m/m0, wet
// initial mass), core_temperature (the particle nearest the initial centroid), surface_temperature
// (mean over particles with external area), mean/min/max_temperature, moisture_mass, biomass_mass,
// char_mass, total_mass, heat_in, sensible_heat, latent_heat, reaction_heat (J since t = 0),
// energy_residual (heat_in - sensible - latent - reaction, J), external_area, particle_volume,
// transport_limit (the smallest local stability limit of the last step, s).
HistoryTable makeThermalHistoryTable();
// The transport columns alone (from mass_ratio on), appended to the mechanics columns in coupled runs.
void addTransportColumns(HistoryTable& h);

// A per-particle or per-bond field written into snapshots beside the standard ones.
struct FieldRef {
  std::string name, unit;
  const std::vector<double>* data;
};

struct ResultsInfo {
  std::string scene;          // resolved scene (TOML)
  std::string sceneFile, structureFile, backend, restartedFrom;
  std::string precision = "double";  // the run's real type: "double" or "float"
  // false (runs without mechanics): snapshots hold position, radius, mass, flags, bond radius and
  // broken flags, plus the FieldRefs, not the (zero) velocities, forces and bond loads.
  bool mechanicsFields = true;
  // OutputSettings' snapshot_fields (nullopt: all), snapshot_precision and snapshot_compression.
  std::optional<std::vector<std::string>> snapshotFields;
  bool snapshotFloat = false;
  int snapshotCompression = 0;
};

// One dataset of a snapshot's particles/ or bonds/ group, as stored (for the .xdmf).
struct SnapshotField {
  std::string name;
  int cols = 0;        // 0: one value per element; 3: a vector
  int bytes = 8;       // of one value as stored
  bool integer = false;
};

struct SnapshotInfo {
  std::size_t index = 0;
  std::uint64_t step = 0;
  double time = 0;
  std::vector<SnapshotField> particle, bond;  // every dataset it holds, read back from the file
};

// Whether a snapshot selection (OutputSettings::snapshotFields; nullopt: every field) holds `name`.
bool snapshotFieldWanted(const std::optional<std::vector<std::string>>& selection, const std::string& name);

// The optional snapshot fields of a run: the mechanics ones (when it has mechanics) and its
// FieldRefs' names, in the order they are written.
std::vector<std::string> optionalSnapshotFields(bool mechanics, const std::vector<std::string>& extra);

class ResultsWriter {
public:
  // Creates `path` (truncating) and writes the root attributes and /topology of `initial`.
  ResultsWriter(const std::string& path, const ResultsInfo& info, const State<double>& initial);
  ~ResultsWriter();
  ResultsWriter(const ResultsWriter&) = delete;
  ResultsWriter& operator=(const ResultsWriter&) = delete;

  void snapshot(const State<double>& s, const std::vector<FieldRef>& particleFields = {},
                const std::vector<FieldRef>& bondFields = {});
  // Copies the snapshots of another results file (a restart's): those with step <= maxStep for
  // which keep(step, time) is true (a continued run drops the off-schedule one written at the stop).
  // Each copy is listed with the datasets it holds.
  void copySnapshots(const std::string& from, std::uint64_t maxStep,
                     const std::function<bool(std::uint64_t, double)>& keep);
  // Whether the snapshots hold the optional field `name` (OutputSettings::snapshotFields): the
  // run skips computing those they do not.
  bool wants(const std::string& name) const;
  // InputError unless every name of OutputSettings::snapshotFields is one of this run's optional
  // fields (the mechanics ones when it has mechanics, and `extra`: its FieldRefs' names). The
  // runners call it before the first step, fresh runs and restarts alike.
  void requireKnownFields(const std::vector<std::string>& extra) const;
  const std::vector<SnapshotInfo>& snapshots() const { return snapshots_; }

  // (Re)writes /history, /events and /checkpoint, then flushes the file to disk so that it is a
  // valid, restartable file from here on.
  // A conversion run also saves its transport state (/checkpoint/transport).
  void checkpoint(const State<double>& s, const RunLog& log, const HistoryTable& history,
                  const TransportState* transport = nullptr);
  // Final attributes; closes the file (errors surface here, e.g. a full disk).
  void finish(bool complete, const std::string& stopReason);

private:
  std::string path_, precision_;
  std::string slot_;  // the committed checkpoint group ("checkpoint_a" / "checkpoint_b"; empty: none yet)
  bool mechanicsFields_ = true;
  std::optional<std::vector<std::string>> fields_;
  bool float_ = false;
  int deflate_ = 0;
  long long file_ = -1;
  std::vector<SnapshotInfo> snapshots_;
};

struct Checkpoint {
  State<double> state;        // a float run's values, exactly (convertState<float> gives them back)
  std::string precision;      // "double" or "float": the real type of the run that wrote it
  RunLog log;
  HistoryTable history;       // the rows up to the checkpoint
  std::optional<TransportState> transport;  // a conversion run's (then `history` has the thermal columns)
  std::string scene;          // the resolved scene it ran
  std::string sceneFile, structureFile;
};

// Reads the /checkpoint (and /history) of a results file. InputError naming the file and the
// dataset for anything missing or inconsistent.
Checkpoint readCheckpoint(const std::string& path);

// The .xdmf sidecar: a temporal collection of the snapshots, each with the particles as a
// polyvertex (point fields) and the bonds as 2-node polylines (cell fields).
std::string resultsXdmf(const std::vector<SnapshotInfo>& snapshots, std::size_t particles, std::size_t bonds,
                        const std::string& h5FileName);

// history.csv: a header line of "name [unit]" and one line per row (round-trip precision).
std::string historyCsv(const HistoryTable& h);

}  // namespace pbpm
