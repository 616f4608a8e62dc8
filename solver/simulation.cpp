#include "solver/simulation.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "common/progress.h"
#include "solver/cpu/cpu_backend.h"

namespace pbpm {

template <class T>
std::unique_ptr<Backend<T>> makeCpuBackend(State<T>& state, const ModelTables<T>& tables, const Scene& scene) {
  return std::make_unique<CpuBackend<T>>(state, tables, scene);
}

template <class T>
Simulation<T>::Simulation(const Scene& scene, BackendFactory<T> backend, bool checkTimestep) : scene_(scene) {
  validateScene(scene_);
  state_ = makeState<T>(scene_);
  tables_ = makeModelTables<T>(scene_);
  estimate_ = estimateTimestep(state_, tables_, scene_);
  const double dt = scene_.timestep.dt;
  if (checkTimestep && dt > estimate_.critical && !scene_.timestep.allowAboveCritical) {
    std::ostringstream o;
    o.precision(4);
    o << "scene: timestep.dt = " << dt << " s is above the " << estimate_.describe() << "; use dt <= "
      << estimate_.critical << " s or set timestep.allowAboveCritical";
    throw InputError(o.str());
  }
  backend_ = (backend ? backend : &makeCpuBackend<T>)(state_, tables_, scene_);
  backend_->prime(stats_);
  recordEvents();
  capacity_ = energyCapacity();
  energyBudget_ = backend_->energies().total() + 1e-6 * capacity_;
}

template <class T>
void Simulation<T>::recordEvents() {
  broken_.insert(broken_.end(), stats_.broken.begin(), stats_.broken.end());
  removed_.insert(removed_.end(), stats_.removed.begin(), stats_.removed.end());
}

template <class T>
Simulation<T>::~Simulation() = default;

// Elastic energy the intact bonds can hold at their strength in tension, sum (sigma A)^2 l / (2 E A):
// its 1e-6 is the floor of the energy watch (a scene at rest has no energy to compare with).
template <class T>
double Simulation<T>::energyCapacity() const {
  const BondArrays<T>& b = state_.bonds;
  double e = 0;
  for (std::size_t k = 0; k < b.size(); ++k) {
    if (b.status[k] != kBondIntact) continue;
    const BondParams<T>& p = tables_.bond[b.material[k]];
    const double area = bondSection(double(b.radius[k])).area;
    const double f = double(p.normalStrength) * area;
    e += f * f * double(b.restLength[k]) / (2.0 * double(p.youngsModulus) * area);
  }
  return e;
}

template <class T>
const StepStats& Simulation<T>::step() {
  backend_->step(stats_);
  recordEvents();
  energyBudget_ += stats_.inputPower * scene_.timestep.dt;
  checkBlowup();
  return stats_;
}

template <class T>
void Simulation<T>::checkBlowup() {
  const double ke = stats_.kineticEnergy;
  const BlowupSettings& b = scene_.blowup;
  const bool finite = std::isfinite(ke), fast = stats_.maxStepOverRadius > b.maxStepOverRadius,
             spinning = stats_.maxRotationPerStep > b.maxRotationPerStep;
  if (finite && !spinning && stats_.maxRotationPerStep > b.rotationWarnPerStep && !rotationWarned_) {
    rotationWarned_ = true;
    std::ostringstream o;
    o.precision(4);
    o << "a particle rotated " << stats_.maxRotationPerStep << " rad in one step at step " << state_.step
      << " (t = " << state_.time << " s), above " << b.rotationWarnPerStep
      << " rad: it spun up during the run; the rotation update gains energy at this rate (dt = " << scene_.timestep.dt
      << " s; a step of " << kMaxRotationPerStep * scene_.timestep.dt / stats_.maxRotationPerStep
      << " s would keep it at the estimate's " << kMaxRotationPerStep << " rad)";
    energyWarning_ += (energyWarning_.empty() ? "" : "; ") + o.str();
  }
  double total = ke;
  if (finite && !fast && state_.step % static_cast<std::uint64_t>(b.energyCheckEvery) == 0)
    total = backend_->energies().total();
  const bool energetic = total > b.energyRatio * energyBudget_;
  if (finite && !fast && !energetic && total > b.energyWarnRatio * energyBudget_ && !energyWarned_) {
    energyWarned_ = true;
    std::ostringstream o;
    o.precision(4);
    o << "the total energy reached " << total / energyBudget_ << " x the energy the system can have ("
      << energyBudget_ << " J: its initial energy, the work put in and a floor) at step " << state_.step
      << " (t = " << state_.time << " s): energy it was not given, the step is likely too large for some mode; dt = "
      << scene_.timestep.dt << " s against the " << estimate_.describe();
    energyWarning_ += (energyWarning_.empty() ? "" : "; ") + o.str();
  }
  if (finite && !fast && !spinning && !energetic) return;
  std::ostringstream o;
  o.precision(4);
  o << "simulation blew up at step " << state_.step << " (t = " << state_.time << " s): ";
  if (!finite)
    o << "the kinetic energy is not finite";
  else if (fast)
    o << "a particle moved " << stats_.maxStepOverRadius << " of its radius in one step (limit "
      << b.maxStepOverRadius << ")";
  else if (spinning)
    o << "a particle rotated " << stats_.maxRotationPerStep << " rad in one step (limit " << b.maxRotationPerStep
      << " rad: the rotation update means nothing there)";
  else
    o << "the total energy " << total << " J exceeds " << b.energyRatio << " x the energy the system can have ("
      << energyBudget_ << " J)";
  o << "; dt = " << scene_.timestep.dt << " s against the " << estimate_.describe();
  if (scene_.timestep.dt > estimate_.critical) o << " (allowAboveCritical was set)";
  throw SimulationError(o.str());
}

template <class T>
std::uint64_t Simulation<T>::run(std::uint64_t steps, const Observer& observer, std::uint64_t every,
                                 Progress* progress) {
  if (every == 0) every = 1;
  for (std::uint64_t k = 1; k <= steps; ++k) {
    step();
    if (progress) progress->advance();
    const bool last = k == steps || (progress && Progress::cancelled());
    if (observer && (k % every == 0 || last) && !observer(*this)) return k;
    if (last) return k;
  }
  return steps;
}

template <class T>
std::uint64_t Simulation<T>::runUntil(double endTime, const Observer& observer, std::uint64_t every,
                                      Progress* progress) {
  const double remaining = endTime - state_.time;
  if (!(remaining > 0)) return 0;
  // Round so that a float-inexact endTime / dt does not add a step.
  const auto steps = static_cast<std::uint64_t>(std::ceil(remaining / scene_.timestep.dt - 1e-9));
  return run(steps, observer, every, progress);
}

template <class T>
Energies Simulation<T>::energies() const {
  return backend_->energies();
}

template <class T>
std::vector<Vec3d> Simulation<T>::wallForces() const {
  return {stats_.wallForce.begin(), stats_.wallForce.begin() + state_.walls.size()};
}

template <class T>
void Simulation<T>::geometryChanged() {
  backend_->geometryChanged();
  reprime(false);
}

template <class T>
void Simulation<T>::geometryChangedOnDevice() {
  backend_->geometryChangedOnDevice();
  reprime(false);
}

template <class T>
void Simulation<T>::stateChanged() {
  backend_->stateChanged();
  reprime(true);
}

template <class T>
void Simulation<T>::reprime(bool capacity) {
  backend_->prime(stats_);
  recordEvents();
  if (capacity) capacity_ = energyCapacity();
  energyBudget_ = std::max(energyBudget_, backend_->energies().total() + 1e-6 * capacity_);
}

namespace {

void requireSize(std::size_t got, std::size_t want, const char* what) {
  if (got != want)
    throw InputError("checkpoint: " + std::string(what) + " has " + std::to_string(got) + " entries; expected " +
                     std::to_string(want) + " (the scene's)");
}

}  // namespace

template <class T>
void Simulation<T>::restore(const State<T>& saved, const RunLog& log) {
  const std::size_t n = state_.particles.size(), m = state_.bonds.size(), w = state_.walls.size();
  const ParticleArrays<T>& p = saved.particles;
  for (std::size_t got : {p.position.size(), p.velocity.size(), p.angularVelocity.size(), p.force.size(),
                          p.torque.size(), p.radius.size(), p.mass.size(), p.inertia.size(), p.material.size(),
                          p.flags.size()})
    requireSize(got, n, "particle arrays");
  const BondArrays<T>& b = saved.bonds;
  for (std::size_t got : {b.pair.size(), b.radius.size(), b.restLength.size(), b.material.size(),
                          b.shearForce.size(), b.bendingMoment.size(), b.torsionMoment.size(), b.status.size()})
    requireSize(got, m, "bond arrays");
  requireSize(saved.walls.size(), w, "walls");
  requireSize(saved.wallShear.size(), n * w, "wall_shear");
  requireSize(saved.contacts.shear.size(), saved.contacts.pair.size(), "contact shear");
  for (std::size_t k = 0; k < n; ++k)
    if (p.material[k] >= scene_.particleMaterials.size())
      throw InputError("checkpoint: particle " + std::to_string(k) + " has material " + std::to_string(p.material[k]) +
                       "; the scene has " + std::to_string(scene_.particleMaterials.size()));
  for (std::size_t k = 0; k < m; ++k)
    if (b.material[k] >= scene_.bondMaterials.size() || b.pair[k].i >= n || b.pair[k].j >= n)
      throw InputError("checkpoint: bond " + std::to_string(k) + " has a material or particle index out of range");

  state_ = saved;
  backend_->stateChanged();
  backend_->prime(stats_);
  backend_->syncToHost();  // the backend's rebuilt contact list (CPU: already the host's)
  // The priming pass rotated and re-scaled the springs at dt = 0: put the saved values back.
  ParticleArrays<T>& q = state_.particles;
  q.force = p.force;
  q.torque = p.torque;
  BondArrays<T>& c = state_.bonds;
  c.shearForce = b.shearForce;
  c.bendingMoment = b.bendingMoment;
  c.torsionMoment = b.torsionMoment;
  c.status = b.status;
  state_.wallShear = saved.wallShear;
  // The rebuilt list holds every pair of the saved one that can touch; carry its history by key
  // (pairs new to the list are not in contact: zero).
  ContactHistory<T>& h = state_.contacts;
  const ContactHistory<T>& hs = saved.contacts;
  for (std::size_t k = 0; k < h.size(); ++k) {
    const auto it = std::lower_bound(hs.pair.begin(), hs.pair.end(), h.pair[k]);
    h.shear[k] = (it != hs.pair.end() && *it == h.pair[k]) ? hs.shear[it - hs.pair.begin()] : Vec3<T>{T(0), T(0), T(0)};
  }
  backend_->loadsRestored();
  broken_ = log.broken;
  removed_ = log.removed;
  energyBudget_ = log.energyBudget;
}

template <class T>
void History::record(const Simulation<T>& sim, bool elastic) {
  const StepStats& s = sim.lastStep();
  step.push_back(sim.stepCount());
  time.push_back(sim.time());
  kineticEnergy.push_back(s.kineticEnergy);
  rotationalEnergy.push_back(s.rotationalEnergy);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Energies e = elastic ? sim.energies() : Energies{nan, nan, nan, nan};
  bondEnergy.push_back(e.bond);
  contactEnergy.push_back(e.contact);
  brokenBonds.push_back(sim.breakEvents().size());
  removedParticles.push_back(sim.removalEvents().size());
  wallForce.push_back(sim.wallForces());
}

template std::unique_ptr<Backend<double>> makeCpuBackend<double>(State<double>&, const ModelTables<double>&,
                                                                 const Scene&);
template std::unique_ptr<Backend<float>> makeCpuBackend<float>(State<float>&, const ModelTables<float>&, const Scene&);
template class Simulation<double>;
template class Simulation<float>;
template void History::record<double>(const Simulation<double>&, bool);
template void History::record<float>(const Simulation<float>&, bool);

}  // namespace pbpm
