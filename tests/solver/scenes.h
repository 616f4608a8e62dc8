#pragma once
// Small scenes shared by the solver tests.
#include <cmath>
#include <cstdint>
#include <random>

#include "solver/scene.h"
#include "solver/scene_builder.h"
#include "solver/simulation.h"

namespace pbpm::test {

// The brief's material: R = 130 um, rho = 1200 kg/m^3, E = 160 MPa, nu = 0.3.
inline constexpr double kRadius = 130e-6;
inline constexpr double kDensity = 1200.0;
inline constexpr double kE = 160e6;
inline constexpr double kNu = 0.3;
inline constexpr double kPi = 3.14159265358979323846;

inline double sphereMass(double r = kRadius, double rho = kDensity) { return rho * 4.0 / 3.0 * kPi * r * r * r; }

inline Scene baseScene(double dt) {
  Scene s;
  s.particleMaterials = {ParticleMaterial{"pellet", kDensity, kE, kNu}};
  s.bondMaterials = {BondMaterial{"bond", kE, kNu, 30e6, 30e6}};
  s.timestep.dt = dt;
  return s;
}

inline ParticleSpec particle(Vec3d x, Vec3d v = {}, double r = kRadius) {
  ParticleSpec p;
  p.position = x;
  p.velocity = v;
  p.radius = r;
  return p;
}

// Uniform random velocities and angular velocities of the given scales, deterministic per seed.
inline void randomize(Scene& s, double v, double w, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (ParticleSpec& p : s.particles) {
    p.velocity = {v * u(rng), v * u(rng), v * u(rng)};
    p.angularVelocity = {w * u(rng), w * u(rng), w * u(rng)};
  }
}

// The scene's critical step estimate (its dt may be anything: the check is off for the estimate).
inline double criticalOf(Scene s) {
  s.timestep.allowAboveCritical = true;
  return Simulation<double>(s).timestepEstimate().critical;
}

}  // namespace pbpm::test
