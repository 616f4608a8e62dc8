#pragma once
// The bpm-run driver as a library call (the program parses arguments and calls runScene; the
// validation tests call it directly or run the program): scene file (+ structure) -> Simulation ->
// results.h5 + .xdmf + history.csv, with progress, periodic checkpoints, SIGINT checkpoints and
// restart.
#include <cstdint>
#include <string>

#include "solver/conversion/transport.h"
#include "solver/external_area.h"
#include "solver/simulation.h"

namespace pbpm {

struct RunOptions {
  std::string scene;       // scene.toml; may be empty with restart (the stored scene is used)
  std::string structure;   // structure.h5 (overrides [structure].file)
  std::string out;         // results.h5; <stem>.xdmf and <stem>.history.csv are written next to it
  std::string restart;     // results.h5 of an earlier run to continue from its checkpoint
  // The solver's real type: "double", "mixed" (Scene::mixedPrecision), "float", or "" = double, with
  // restart the checkpoint's (a restart given another precision than its checkpoint's is refused).
  // Outputs are float64 either way.
  std::string precision;
  BackendFactory<double> backend = nullptr;       // for precision double and mixed; nullptr: CPU
  BackendFactory<float> backendFloat = nullptr;   // for precision float; nullptr: CPU
  TransportFactory transport = nullptr;           // scenes with transport; nullptr: CPU
  AreaProviderFactory areaProvider = nullptr;     // in-run surface detection (coupled runs); nullptr: none
  std::string backendName = "cpu";
  bool quiet = false;
};

struct RunSummary {
  std::uint64_t steps = 0;        // steps done by this call
  std::uint64_t totalSteps = 0;   // step count at the end
  double simulatedTime = 0;       // s, at the end
  double wallSeconds = 0;
  double nsPerBondStep = 0;       // wall time / (steps x bonds); 0 without bonds
  std::uint64_t particles = 0, bonds = 0, brokenBonds = 0, removedParticles = 0;
  double energyStart = 0, energyEnd = 0;  // J, kinetic + elastic, at the first and the last record
  double workBound = 0;           // J, upper bound of the work put in (walls, prescribed, gravity)
  double dt = 0, criticalDt = 0;  // s
  std::string stopReason;         // end_time, max_steps, broken_bond_fraction, kinetic_energy, interrupted
  std::string backend;            // "cpu" or "cuda"
  std::string precision;          // "double", "mixed" or "float"
  // Runs with transport (thermal/conversion): the transport step and its limit, the final mass
  // ratio and the energy balance residual (heat in - sensible - latent - reaction) / heat in.
  bool transport = false;
  double transportDt = 0, transportLimit = 0, massRatio = 1, heatIn = 0, energyResidual = 0;
  std::uint64_t transportSplitSteps = 0;  // transport steps run in sub-steps (the limit fell below dt)
  std::uint64_t surfaceUpdates = 0;  // coupled runs: external-area re-detections and their wall time
  double surfaceSeconds = 0;
  // Where the wall time went: neighbour-list builds (contacts on), seconds in the mechanical steps
  // and in the transport steps with their shrinkage hand-over (coupled runs).
  std::uint64_t neighbourBuilds = 0;
  // Coupled runs: breakages within 0.5 s after their bond's char onset (X_C >= 0.1; Sect. 3.3's
  // "85 % of the bond breakages within 0.5 s after dX_C > 0.1") and before any onset.
  std::uint64_t breakagesWithinHalfSecondOfCharOnset = 0, breakagesBeforeCharOnset = 0, breakagesByLoad = 0;
  double mechanicsSeconds = 0, transportSeconds = 0;
  std::string energyWarning;      // Simulation::energyWarning() ("" = none)
  std::string summaryText() const;
};

// Throws InputError (bad scene, structure, restart file, dt above the critical estimate unless the
// scene allows it), SimulationError (blow-up) or std::runtime_error (I/O). Nothing is left at
// `out` unless the run completed or was interrupted (then the file holds its checkpoint).
RunSummary runScene(const RunOptions& options);

}  // namespace pbpm
