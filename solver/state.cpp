#include "solver/state.h"

#include <cmath>

namespace pbpm {

template <class T>
State<T> makeState(const Scene& scene) {
  State<T> s;
  const std::size_t n = scene.particles.size();
  ParticleArrays<T>& p = s.particles;
  p.position.resize(n);
  p.velocity.resize(n);
  p.angularVelocity.resize(n);
  p.force.assign(n, {T(0), T(0), T(0)});
  p.torque.assign(n, {T(0), T(0), T(0)});
  p.radius.resize(n);
  p.mass.resize(n);
  p.inertia.resize(n);
  p.material.resize(n);
  p.flags.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const ParticleSpec& q = scene.particles[k];
    const double mass = particleMass(scene, q) * scene.timestep.massScaling;
    p.position[k] = vec3Cast<T>(q.position);
    p.velocity[k] = vec3Cast<T>(q.velocity);
    p.angularVelocity[k] = vec3Cast<T>(q.angularVelocity);
    p.radius[k] = T(q.radius);
    p.mass[k] = T(mass);
    p.inertia[k] = T(0.4 * mass * q.radius * q.radius);
    p.material[k] = q.material;
    p.flags[k] = kParticleActive | (q.prescribed ? kParticlePrescribed : 0);
  }

  const std::size_t m = scene.bonds.size();
  BondArrays<T>& b = s.bonds;
  b.pair.resize(m);
  b.radius.resize(m);
  b.restLength.resize(m);
  b.material.resize(m);
  b.shearForce.assign(m, {T(0), T(0), T(0)});
  b.bendingMoment.assign(m, {T(0), T(0), T(0)});
  b.torsionMoment.assign(m, T(0));
  b.status.assign(m, 0);
  for (std::size_t k = 0; k < m; ++k) {
    const BondSpec& q = scene.bonds[k];
    b.pair[k] = {q.i, q.j};
    b.radius[k] = T(q.radius);
    b.restLength[k] = initialRestLength<T>(scene, q);
    b.material[k] = q.material;
  }

  for (const WallSpec& w : scene.walls) {
    s.walls.plane.push_back({vec3Cast<T>(w.point), vec3Cast<T>(w.normal / norm(w.normal)), vec3Cast<T>(w.velocity)});
    s.walls.material.push_back(w.material);
    s.walls.name.push_back(w.name);
  }
  s.wallShear.assign(n * scene.walls.size(), {T(0), T(0), T(0)});
  return s;
}

template State<double> makeState<double>(const Scene&);
template State<float> makeState<float>(const Scene&);

}  // namespace pbpm
