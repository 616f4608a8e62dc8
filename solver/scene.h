#pragma once
// The scene: everything a run needs, as plain data that a program builds in code or a scene-file
// parser fills field by field. SI units throughout. Defaults are the paper's values where it gives
// them (E = 160 MPa, sigma_max = tau_max = 30 MPa, dt 6e-7 s is the paper's but must pass the
// critical-step check) and DESIGN.md's otherwise (Poisson ratio 0.3). validateScene() checks it and
// throws InputError naming the field ("scene: particles[3].radius is -1; expected > 0").
#include <cstdint>
#include <string>
#include <vector>

#include "solver/models/integrate.h"
#include "solver/models/particle_conversion.h"
#include "solver/models/shrinkage.h"
#include "solver/vec3.h"

namespace pbpm {

struct ParticleMaterial {
  std::string name = "particle";
  double density = 1200.0;        // kg/m^3 (mass = density * 4/3 pi R^3 unless a particle gives one)
  double youngsModulus = 160e6;   // Pa
  double poissonRatio = 0.3;
};

struct BondMaterial {
  std::string name = "bond";
  double youngsModulus = 160e6;   // E_b, Pa
  double poissonRatio = 0.3;      // nu_b (G_b = E_b / (2 (1 + nu_b)))
  double normalStrength = 30e6;   // sigma_b,max, Pa
  double shearStrength = 30e6;    // tau_b,max, Pa
};

// Contact law settings for one kind of contact (particle-particle or particle-wall); elastic
// constants come from the two materials.
struct ContactLaw {
  double restitution = 0.5;       // e in (0, 1]
  double friction = 0.5;          // Coulomb mu
  double rollingFriction = 0.0;   // mu_r (0: off)
  bool clampAttraction = false;   // F_n = max(F_n, 0); off = LIGGGHTS default, reproduces e exactly
  bool tangentialDamping = true;
};

struct ParticleSpec {
  Vec3d position{};               // m
  double radius = 0.0;            // m
  Vec3d velocity{};               // m/s
  Vec3d angularVelocity{};        // rad/s
  std::uint16_t material = 0;     // index into Scene::particleMaterials
  double mass = 0.0;              // kg; 0: from the material density
  // Kinematic particle: moves with its given velocity and angular velocity, whatever the forces
  // (grips, fixed supports). Forces on it are still computed and reported.
  bool prescribed = false;
  // External area A_ext of Eq. 17 (m^2, Sect. 2.5.2); < 0: not given (then ThermalSettings's
  // areaSource decides).
  double externalArea = -1.0;
};

struct BondSpec {
  std::uint32_t i = 0, j = 0;     // particle indices
  double radius = 0.0;            // R_b, m
  double restLength = 0.0;        // l_b, m; 0: the centre distance at creation (force-free bond)
  std::uint16_t material = 0;     // index into Scene::bondMaterials
};

struct WallSpec {
  std::string name = "wall";
  Vec3d point{};                  // a point of the plane at t = 0, m
  Vec3d normal{0, 0, 1};          // into the domain (normalised by the solver)
  Vec3d velocity{};               // m/s, constant
  std::uint16_t material = 0;     // index into Scene::particleMaterials (density unused)
};

// Axis-aligned box. Particles whose centre leaves it are removed from the run and reported (their
// bonds are recorded as broken with kBondParticleRemoved). lo > hi in any axis means unbounded.
struct Box {
  Vec3d lo{1, 1, 1};
  Vec3d hi{0, 0, 0};
  bool bounded() const { return lo.x <= hi.x && lo.y <= hi.y && lo.z <= hi.z; }
};

struct TimestepSettings {
  double dt = 6e-7;               // s, fixed
  // Refuse dt above the critical estimate (InputError naming the limit) unless this is set.
  bool allowAboveCritical = false;
  // The contact part of the estimate: Hertz stiffness at an overlap of this fraction of R*
  // (or at the impact overlap of contactImpactVelocity, m/s, whichever is larger), times the
  // number of simultaneous contacts a particle is expected to have.
  double contactOverlapRatio = 0.05;
  double contactImpactVelocity = 0.0;
  int contactCoordination = 6;
  // Mass (density) scaling of the mechanics only: every particle's inertial mass and moment of
  // inertia times this (>= 1). The transport uses the physical masses whatever it is (never the heat
  // capacity). For quasi-static loading (shrinkage over seconds, slow stamps): the critical step
  // grows with its square root; gravity acts on the scaled mass.
  double massScaling = 1.0;
};

struct DampingSettings {
  DampingKind kind = DampingKind::None;
  double coefficient = 0.0;       // Viscous: c in 1/s; Local: alpha in [0, 1)
};

struct ContactSettings {
  bool enabled = true;            // particle-particle contact detection (walls work regardless)
  double skin = 0.0;              // Verlet skin, m; 0: 0.1 of the mean particle radius
};

struct BlowupSettings {
  // The run stops with a SimulationError when
  // - the kinetic energy is not finite (checked every step);
  // - a particle moves more than maxStepOverRadius of its radius in one step (every step; contacts
  //   would be stepped over; physical runs move ~1e-3 R per step);
  // - the total energy (kinetic + elastic) exceeds energyRatio times what the system can have: its
  //   initial energy plus the work done by walls, prescribed particles and gravity (dissipation and
  //   breakage only remove energy), plus a floor of 1e-6 of the elastic energy its bonds can hold at
  //   their strength. Checked every energyCheckEvery steps (one pass over bonds and contacts); an
  //   unstable mode grows by a factor > 2 per step, so it is caught long before overflow.
  // - a free particle rotates more than maxRotationPerStep (rad) in one step (every step): a
  //   twelfth of a turn per step, where the rotation update means nothing. (Bonded pairs become
  //   unstable from ~0.015-0.02 rad per step, but fragments of mass-scaled devolatilization runs
  //   spin at up to ~0.02 without the energy watch seeing a gain: that range is a warning.)
  // Below that, a total energy above energyWarnRatio times what the system can have is a warning
  // (Simulation::energyWarning(); bpm-run prints it): energy the system was not given, from a step
  // too large for some mode, that grows slowly instead of blowing up. So is a rotation above
  // rotationWarnPerStep (2 x the estimate's kMaxRotationPerStep: a particle spun up during the run;
  // an undamped pair there drifts by ~10 % per 10^6 steps).
  double maxStepOverRadius = 0.5;
  double maxRotationPerStep = 0.5;
  double rotationWarnPerStep = 0.002;
  double energyRatio = 10;
  double energyWarnRatio = 1.5;
  int energyCheckEvery = 10;
};

// Where the particles' initial external areas come from.
enum class AreaSource : unsigned char {
  Given = 0,   // ParticleSpec::externalArea (a structure's /particles/external_area); missing = 0
  Sphere = 1,  // 4 pi r0^2 for every particle (a free particle: the single-particle validation)
  Detect = 2,  // found at the start by the surface detection of Sect. 2.5.2 (coupled runs: a slice,
               // whose cut faces the structure's areas do not know)
};

// Heat transfer, drying, pyrolysis and shrinkage (Sect. 2.3-2.6). Each module is a switch: a scene
// models only what it needs. Defaults are the paper's values (Table 1, Sect. 2.5, 3.1).
struct ThermalSettings {
  bool mechanics = true;   // bonds, contacts and walls (the mechanical solver)
  bool thermal = false;    // conduction (Eq. 18) and external heat (Eq. 17)
  bool chemistry = false;  // drying and devolatilization (Eqs. 19-23); needs thermal
  bool shrinkage = false;  // Eqs. 33-37; needs chemistry
  double dt = 0.0;                    // s, the transport step (0: dtFractionOfLimit decides)
  double dtFractionOfLimit = 0.9;     // dt = this x the stability limit when dt is 0 (bench/NOTES.md: 0.9 vs 0.25 changes the 1173 K pellet's final mass ratio by 1.1e-5)
  bool allowAboveLimit = false;       // run a dt above the stability limit (not monotone)
  double initialTemperature = 300;    // K, every particle
  double moistureFraction = 0.08;     // wet-basis moisture mass fraction at t = 0, in [0, 1)
  AreaSource areaSource = AreaSource::Given;
  // > 0: the initial areas are scaled so that their sum is this (m^2), e.g. a smooth body's
  // geometric area in place of the detected (rougher) voxel surface of a validation.
  double externalAreaTotal = 0.0;
  // In coupled runs (mechanics on): re-detect the external areas (Sect. 2.5.2 on the voxelized
  // current structure) every this many newly broken bonds and/or this interval of simulated time
  // (0: off). Needs bpm-run's imaging area provider.
  std::uint64_t surfaceUpdateBrokenBonds = 0;
  double surfaceUpdateBrokenFraction = 0.0;  // the same trigger as a fraction of the bonds (0: off)
  double surfaceUpdateInterval = 0.0;     // s
  // > 0: a re-detection runs on a background thread, on the geometry of the transport step that
  // triggered it, while the run goes on, and its areas take effect this many transport steps later
  // (scaled by (r_now / r_then)^2, like shrinkage): deterministic, whatever the thread timing.
  // 0: detected and applied at once, the run waiting.
  std::uint64_t surfaceUpdateLag = 0;
  double surfaceVoxelSize = 12e-6;        // m, of the re-detection (the paper's CT voxel)
  double surfaceProbeDiameter = 100e-6;   // m (the bed material, Sect. 2.5.2)
  ConversionLaws laws;                // species, external heat, drying, pyrolysis
  ShrinkageParams shrink;
  bool active() const { return thermal; }
};

struct Scene {
  std::vector<ParticleMaterial> particleMaterials{ParticleMaterial{}};
  std::vector<BondMaterial> bondMaterials{BondMaterial{}};
  ContactLaw particleContact;
  ContactLaw wallContact;
  std::vector<ParticleSpec> particles;
  std::vector<BondSpec> bonds;
  std::vector<WallSpec> walls;
  Vec3d gravity{};                // m/s^2
  Box domain;
  double endTime = 0.0;           // s (Simulation::runUntil(scene.endTime))
  TimestepSettings timestep;
  DampingSettings damping;
  ContactSettings contacts;
  BlowupSettings blowup;
  ThermalSettings thermal;
  // Mixed precision (bpm-run --precision mixed; State<double> only): particle positions,
  // velocities, forces and their integration stay double; every bond's law and loads are float, on
  // its radius and rest length rounded to float and springs that hold float values (State keeps
  // them in its double arrays; the CUDA backend in float arrays): models/bond.h, mixedBond. Set by
  // the program, not by the scene file: like --precision it is a choice of the run.
  bool mixedPrecision = false;
};

// The most walls a scene may have (their forces are reduced in fixed-size arrays).
inline constexpr int kMaxWalls = 16;

// Throws InputError for the first invalid field.
void validateScene(const Scene& scene);

// A particle's physical mass: its own, or its material's density x 4/3 pi r^3 (kg). The mechanics
// multiplies it by timestep.massScaling; the transport uses it as it is.
inline double particleMass(const Scene& scene, const ParticleSpec& q) {
  if (q.mass > 0) return q.mass;
  return scene.particleMaterials[q.material].density * 4.0 / 3.0 * 3.14159265358979323846 * q.radius * q.radius * q.radius;
}

}  // namespace pbpm
