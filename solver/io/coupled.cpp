#include "solver/io/coupled.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <sstream>

#include "common/error.h"

namespace pbpm {

namespace {
constexpr double kGuard = 1.1;  // a limit below this x dt makes the next step undoable
constexpr std::uint64_t kMaxSplit = 10000;  // sub-steps per transport step at most
// What a transport step writes (TransportPass::step and its shrinkage), kept to undo one.
constexpr std::array kStepFields{&TransportState::temperature, &TransportState::moisture, &TransportState::biomass,
                                 &TransportState::charMass,    &TransportState::porosity, &TransportState::radius,
                                 &TransportState::externalArea, &TransportState::bondRadius, &TransportState::bondLength};
constexpr std::array kStepBalances{&TransportState::heatIn,     &TransportState::sensible,  &TransportState::latent,
                                   &TransportState::reaction,   &TransportState::evaporated, &TransportState::volatiles,
                                   &TransportState::time};
void copyStepFields(const TransportState& from, TransportState& to) {
  for (auto m : kStepFields) to.*m = from.*m;
  for (auto m : kStepBalances) to.*m = from.*m;
  to.step = from.step;
}
}  // namespace

template <class T>
CoupledTransport<T>::CoupledTransport(const RunConfig& cfg, Simulation<T>& sim, const RunOptions& opt,
                                      const Checkpoint* cp)
    : scene_(sim.scene()), st_(makeTransportState(sim.scene())) {
  const ThermalSettings& t = scene_.thermal;
  limit_ = transportLimit(st_, scene_);
  const double wanted = transportTimestep(cfg, limit_);
  // The transport step is a whole number of mechanical steps, at most the wanted one.
  const double ratio = std::floor(wanted / sim.dt() * (1 + 1e-12));
  substeps_ = ratio < 1 ? 1 : ratio > 1e9 ? std::uint64_t(1000000000) : static_cast<std::uint64_t>(ratio);
  dt_ = double(substeps_) * sim.dt();
  if (dt_ > limit_.dt && !t.allowAboveLimit) {
    std::ostringstream o;
    o.precision(4);
    o << cfg.sceneFile << ": the mechanical step time.dt = " << sim.dt() << " s is above the " << limit_.describe()
      << " (a transport step is at least one mechanical step); use a smaller time.dt or mass scaling";
    throw InputError(o.str());
  }
  // l_b0 of Eq. 36, as makeState set it.
  restLength0_.resize(scene_.bonds.size());
  for (std::size_t k = 0; k < scene_.bonds.size(); ++k) restLength0_[k] = double(initialRestLength<T>(scene_, scene_.bonds[k]));
  brokenTrigger_ = t.surfaceUpdateBrokenBonds;
  if (t.surfaceUpdateBrokenFraction > 0)
    brokenTrigger_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(t.surfaceUpdateBrokenFraction *
                                                                                     double(scene_.bonds.size()))));
  if (brokenTrigger_ || t.surfaceUpdateInterval > 0 || t.areaSource == AreaSource::Detect) {
    if (!opt.areaProvider)
      throw InputError(cfg.sceneFile + ": thermal.surface_update_* and external_area = \"detect\" need the imaging "
                       "surface detection, which this build of bpm-run lacks (built without imaging)");
    areas_ = opt.areaProvider(t.surfaceVoxelSize, t.surfaceProbeDiameter);
  }
  if (cp) {
    if (!cp->transport)
      throw InputError("--restart '" + opt.restart + "': its checkpoint has no transport state (a run without thermal)");
    restoreTransport(st_, *cp->transport, "--restart '" + opt.restart + "'");
  }
  core_ = coreParticle(st_);
  pass_ = (opt.transport ? opt.transport : &makeCpuTransport)(st_, scene_);
  if (!cp) {
    st_.lastLimit = limit_.dt;
    st_.surfaceBroken = sim.breakEvents().size();
    st_.surfaceTime = st_.time;
    if (t.areaSource == AreaSource::Detect) updateSurface(sim);  // the areas of the specimen as given
  }
}

template <class T>
void CoupledTransport<T>::afterStep(Simulation<T>& sim) {
  if (sim.stepCount() % substeps_ != 0) return;
  // The positions and intact bonds into the transport: on the device when both run there (no host
  // copies), else through the host.
  DeviceGeometry g;
  const bool onDevice = sim.deviceGeometry(g) && pass_->pullGeometry(g);
  if (!onDevice) {
    sim.syncGeometryToHost();
    const State<T>& m = sim.state();
    for (std::size_t k = 0; k < st_.size(); ++k) st_.position[k] = vec3Cast<double>(m.particles.position[k]);
    for (std::size_t b = 0; b < st_.bonds(); ++b) st_.bondIntact[b] = m.bonds.status[b] == kBondIntact;
    pass_->inputsChanged();  // only these two changed on the host (surface updates upload the rest)
  }
  // The local limit C / (sum G + A h) may fall below the step: after the areas changed (a surface
  // update) or when the last step's limit was within 10 % of the step, the step is undoable and,
  // when it ran above its limit, is redone in sub-steps (the paper-sized 1173 K run stays above
  // 1.11 dt: never undoable there, bench/NOTES.md session 15).
  const ThermalSettings& t = scene_.thermal;
  const bool undoable = !t.allowAboveLimit && (areasJustChanged() || st_.lastLimit < kGuard * dt_);
  if (undoable) {
    pass_->syncToHost();  // a no-op while the host is current (the update uploaded it)
    copyStepFields(st_, undo_);
  }
  std::uint64_t split = std::max<std::uint64_t>(1, st_.subSteps);
  double h = split == 1 ? dt_ : dt_ / double(split);
  double lastLimit = runTransport(split, h);
  // Undone and redone with more sub-steps (the limit also falls within the step as it heats).
  for (int redo = 0; undoable && lastLimit < h * (1 - 1e-12) && redo < 8 && split < kMaxSplit; ++redo) {
    pass_->syncToHost();
    copyStepFields(undo_, st_);
    pass_->stateChanged();
    split = std::min(kMaxSplit, std::max(2 * split, splitFor(lastLimit)));
    h = dt_ / double(split);
    lastLimit = runTransport(split, h);
  }
  if (split > 1) {
    ++splitSteps_;
    // Split until the limit is 10 % above the whole step again; more sub-steps as it keeps falling.
    st_.subSteps = lastLimit >= kGuard * dt_ ? 0 : std::max(split, splitFor(lastLimit));
  }
  st_.lastLimit = lastLimit;
  if (lastLimit < h * (1 - 1e-12) && !t.allowAboveLimit) {
    std::ostringstream o;
    o.precision(4);
    o << "transport step " << st_.step << " (t = " << st_.time << " s): dt = " << h
      << " s is above the local stability limit " << lastLimit << " s";
    if (split > 1) o << " (the step of " << dt_ << " s split into " << split << ")";
    o << "; rerun with a smaller thermal.dt";
    throw SimulationError(o.str());
  }
  pass_->markCharOnset();
  if (scene_.thermal.shrinkage) {
    if (onDevice) {
      pass_->pushGeometry(g, restLength0_);  // shrinkMechanics' values, written on the device
      sim.geometryChangedOnDevice();
    } else {
      pass_->syncToHost();
      shrinkMechanics(sim);
    }
  }
  if (surfacePending() && st_.time >= lagDue()) {
    const auto t0 = std::chrono::steady_clock::now();
    collectSurface();
    applySurface();
    surfaceSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (areas_ && !surfacePending() &&
      ((brokenTrigger_ && sim.breakEvents().size() - st_.surfaceBroken >= brokenTrigger_) ||
       (t.surfaceUpdateInterval > 0 && st_.time - st_.surfaceTime >= t.surfaceUpdateInterval * (1 - 1e-12))))
    t.surfaceUpdateLag > 0 ? startSurface(sim) : updateSurface(sim);
}

template <class T>
double CoupledTransport<T>::runTransport(std::uint64_t split, double h) {
  double limit = 1e300;
  for (std::uint64_t k = 0; k < split; ++k) limit = std::min(limit, pass_->step(h));
  return limit;
}

template <class T>
std::uint64_t CoupledTransport<T>::splitFor(double limit) const {
  if (scene_.thermal.allowAboveLimit || !(limit < dt_ * (1 - 1e-12))) return 1;
  const double n = std::ceil(dt_ / (scene_.thermal.dtFractionOfLimit * limit));
  return !(n < double(kMaxSplit)) ? kMaxSplit : n < 2 ? 2 : static_cast<std::uint64_t>(n);
}

template <class T>
bool CoupledTransport<T>::areasJustChanged() const {
  if (st_.surfaceTime == st_.time) return true;  // an update at the last transport step (or the start)
  if (scene_.thermal.surfaceUpdateLag == 0 || surfacePending()) return false;
  return st_.time >= lagDue() && st_.time - dt_ < lagDue();  // a lagged update applied at the last step
}

template <class T>
double CoupledTransport<T>::lagDue() const {
  return st_.surfaceTime + (double(scene_.thermal.surfaceUpdateLag) - 0.5) * dt_;
}

template <class T>
void CoupledTransport<T>::markTriggered(const Simulation<T>& sim) {
  st_.surfaceBroken = sim.breakEvents().size();
  st_.surfaceTime = st_.time;
  ++surfaceUpdates_;
}

template <class T>
void CoupledTransport<T>::shrinkMechanics(Simulation<T>& sim) {  // after afterStep's syncToHost
  State<T>& m = sim.state();
  for (std::size_t k = 0; k < st_.size(); ++k) m.particles.radius[k] = T(st_.radius[k]);
  for (std::size_t b = 0; b < st_.bonds(); ++b) {
    const double s = st_.bondLength[b] / st_.bondLength0[b];  // Eq. 36's factor (bondLength = length0 x s)
    m.bonds.radius[b] = T(st_.bondRadius[b]);
    m.bonds.restLength[b] = T(restLength0_[b] * s);
  }
  // Inertial masses stay as they are (the mechanics is quasi-static; docs/conversion.md).
  sim.geometryChanged();
}

template <class T>
void CoupledTransport<T>::updateSurface(Simulation<T>& sim) {
  const auto t0 = std::chrono::steady_clock::now();
  pass_->syncToHost();
  AreaQuery q{&st_.position, &st_.radius, &st_.pair, &st_.bondRadius, &st_.bondIntact};
  const std::vector<double> a = areas_->areas(q);
  for (std::size_t k = 0; k < st_.size(); ++k) {
    st_.externalArea[k] = a[k] * st_.areaScale;
    // Shrinkage scales areas by (r/r0)^2 from here on: re-base so that it continues from a.
    const double f = st_.radius[k] > 0 ? st_.radius0[k] / st_.radius[k] : 1.0;
    st_.area0[k] = st_.externalArea[k] * f * f;
  }
  pass_->stateChanged();
  markTriggered(sim);
  surfaceSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class T>
void CoupledTransport<T>::startSurface(Simulation<T>& sim) {
  const auto t0 = std::chrono::steady_clock::now();
  pass_->syncToHost();
  jobRadius_ = st_.radius;
  // The job owns copies of what changes while it runs; the bond pairs never change.
  job_ = std::async(std::launch::async, [provider = areas_.get(), pair = &st_.pair, position = st_.position,
                                         radius = st_.radius, bondRadius = st_.bondRadius, intact = st_.bondIntact] {
    return provider->areas(AreaQuery{&position, &radius, pair, &bondRadius, &intact});
  });
  markTriggered(sim);
  surfaceSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class T>
void CoupledTransport<T>::collectSurface() {
  if (!job_.valid()) return;  // already collected (or restored from a checkpoint)
  const std::vector<double> a = job_.get();
  st_.pendingArea0.resize(st_.size());
  for (std::size_t k = 0; k < st_.size(); ++k) {
    // Re-based with the radius the detection saw, as updateSurface re-bases with the current one.
    const double f = jobRadius_[k] > 0 ? st_.radius0[k] / jobRadius_[k] : 1.0;
    st_.pendingArea0[k] = a[k] * st_.areaScale * f * f;
  }
}

template <class T>
void CoupledTransport<T>::applySurface() {
  pass_->syncToHost();
  for (std::size_t k = 0; k < st_.size(); ++k) {
    st_.area0[k] = st_.pendingArea0[k];
    const double s = st_.radius[k] / st_.radius0[k];  // the shrinkage scaling of the particle pass
    st_.externalArea[k] = st_.area0[k] * s * s;
  }
  st_.pendingArea0.clear();
  pass_->stateChanged();
}

template <class T>
void CoupledTransport<T>::appendRow(std::vector<double>& row) {
  pass_->syncParticlesToHost();
  appendTransportRow(row, st_, transportTotals(st_), core_, st_.lastLimit);
}

template <class T>
std::vector<FieldRef> CoupledTransport<T>::snapshotFields() {
  pass_->syncParticlesToHost();
  std::vector<FieldRef> f = fields_.particle(st_);
  f.push_back({"char_onset_time", "s", &st_.charOnset});
  return f;
}

template <class T>
const TransportState* CoupledTransport<T>::state() {
  collectSurface();  // a checkpoint stores a pending update's areas
  pass_->syncToHost();
  return &st_;
}

template <class T>
const TransportState& CoupledTransport<T>::particles() {
  pass_->syncParticlesToHost();
  return st_;
}

template <class T>
bool CoupledTransport<T>::conversionDone(double fraction) {
  pass_->syncParticlesToHost();
  const TransportTotals t = transportTotals(st_);
  if (t.biomass0 > 0) biomassFraction_ = t.biomass / t.biomass0;
  const bool drying = scene_.thermal.chemistry && scene_.thermal.laws.drying.enabled;
  return (t.moisture <= 0 || !drying) && t.biomass < fraction * t.biomass0;
}

template class CoupledTransport<double>;
template class CoupledTransport<float>;

}  // namespace pbpm
