#pragma once
// The scene file of bpm-run (TOML, docs/scene.md): parsed field by field into pbpm::Scene plus the
// run settings that are not physics (outputs, stop criteria, where the particles come from).
// Every key is known (an unknown one is an error: typos are caught), every value is checked where
// it is read, and errors are InputError "<file>: <key path> is <value>; expected <what> (line L)".
// Host-only (toml++); the solver core does not see this file.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "solver/scene.h"

namespace pbpm {

struct Structure;

inline constexpr int kSceneFormatVersion = 1;

// Output schedule. A record/snapshot is written when its step interval divides the step count, or
// when the time crosses a multiple of its time interval; both 0: only at the start and the end.
struct OutputSettings {
  std::uint64_t historyEverySteps = 0;
  double historyEveryTime = 0;          // s
  std::uint64_t snapshotEverySteps = 0;
  double snapshotEveryTime = 0;         // s
  std::uint64_t checkpointEverySteps = 0;
  double checkpointEveryWallSeconds = 600;  // s of wall time; 0: off (the final one is always written)
  bool elasticEnergy = true;            // bond_energy / contact_energy columns (one extra pass)
  // N: a particle whose particle-particle contact forces sum to at least this counts as one with a
  // significant interaction force (history contact_particle_fraction, Sect. 3.4); 0: 1 % of the
  // mean bond's normal breaking force sigma_b pi R_b^2 at the start.
  double significantContactForce = 0;
  // What a snapshot holds (docs/results.md). Always: particle position, radius, mass, flags; bond
  // radius, broken; wall points. Beyond those the fields named here (nullopt: every field the run
  // has: velocity, angular_velocity, force, torque, rest_length, status, shear_force,
  // bending_moment, torsion_moment, fragment, contact_force and a conversion run's fields).
  std::optional<std::vector<std::string>> snapshotFields;
  bool snapshotFloat = false;     // snapshot_precision = "float": real fields stored as float32
  int snapshotCompression = 0;    // deflate level (1-9, with byte shuffle) of the real fields; 0: off
};

// The run stops at the first criterion met (checked after every step).
struct StopCriteria {
  double endTime = 0;                   // s (Scene::endTime mirrors it); 0: no time limit
  std::uint64_t maxSteps = 0;           // total step count (not steps of this run); 0: none
  double brokenBondFraction = 0;        // stop when broken / total bonds >= this; 0: off
  double kineticEnergyBelow = 0;        // J: stop when the kinetic energy is below this...
  double kineticEnergyAfter = 0;        // s: ...at a time >= this; threshold 0: off
  double biomassFractionBelow = 0;      // conversion: stop when sum m_B / sum m_B0 < this and no moisture is left; 0: off
};

// Initial velocities of the particles whose centre is in [lo, hi] (every particle when no box).
struct InitialVelocity {
  std::optional<Vec3d> lo, hi;          // m
  Vec3d velocity{};                     // m/s
  Vec3d angularVelocity{};              // rad/s
  bool prescribed = false;              // make them kinematic (grips)
};

// Particles and bonds taken from a structure.h5 (ct2bpm build).
struct StructureSource {
  bool used = false;
  std::string file;                     // from the scene, or --structure (which wins)
  std::string sha256;                   // when set, the file must have this SHA-256
  std::uint16_t material = 0, bondMaterial = 0;
  // > 0: each particle's mass = rho_p V_p with rho_p chosen so that the particles' total mass is
  // this x the structure's hull volume (DESIGN.md: the model's mass equals the pellet's), kg/m^3.
  double bulkDensity = 0;
  // > 0: keep only the particles whose centre lies within this length along z, centred on the
  // particles' mean z (a slice of a pellet, e.g. the 1 mm of the paper's compression test), m.
  double sliceLength = 0;
  // > 0: of those, keep only the fragments (components of the bond graph, analysis/fragments.h)
  // that hold at least this fraction of the particles: a devolatilized pellet's loose particles
  // and pieces that flew off are left out of the specimen.
  double minFragmentFraction = 0;
  // Rest lengths of the bonds: "structure" (the file's: length0 of a structure, the shrunk rest
  // length of a results snapshot, so its residual strain is kept) or "distance" (the current centre
  // distance: the state starts force-free).
  std::string restLength = "structure";
};

struct RunConfig {
  std::string sceneFile;                // where it was read from (for messages)
  std::string title;
  Scene scene;
  OutputSettings output;
  StopCriteria stop;
  StructureSource structure;
  std::vector<InitialVelocity> initialVelocities;  // applied to structure particles when loaded
  std::optional<double> dtFractionOfCritical;      // dt = this x the critical estimate
  std::vector<std::size_t> touchingWalls;          // walls moved along their normal to touch the particles
};

// Parses a scene file / text. `where` names the source in messages. Inline particles ([[particle]],
// [[block]]) are resolved and validated; structure particles are added by applyStructure().
RunConfig parseSceneFile(const std::string& path);
RunConfig parseSceneText(const std::string& text, const std::string& where);

// Adds the structure's particles (scene materials, initial velocities) and bonds (rest length =
// length0, or the centre distance with structure.rest_length = "distance"), after the slice of
// structure.slice_length. mass (per structure particle, may be empty) replaces the material
// density's masses unless structure.bulk_density is set. Checks the SHA-256 if the scene gives one;
// sets structure.sha256 otherwise.
void applyStructure(RunConfig& cfg, const Structure& s, const std::string& sha256,
                    const std::vector<double>& mass = {});

// Final checks and derived values: dt from dtFractionOfCritical, validateScene() (its messages
// re-worded to name the scene file). Does not check dt against the critical step (Simulation does).
void resolveScene(RunConfig& cfg);

// The resolved scene as TOML that parseSceneText() reads back to the same RunConfig (numbers in
// shortest round-trip form). Inline particles are written out; structure particles are not (the
// [structure] table with its file and SHA-256 is).
std::string resolvedSceneToml(const RunConfig& cfg);

}  // namespace pbpm
