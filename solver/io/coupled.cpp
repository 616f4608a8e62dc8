#include "solver/io/coupled.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "common/error.h"

namespace pbpm {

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
  sim.syncGeometryToHost();
  const State<T>& m = sim.state();
  for (std::size_t k = 0; k < st_.size(); ++k) st_.position[k] = vec3Cast<double>(m.particles.position[k]);
  for (std::size_t b = 0; b < st_.bonds(); ++b) st_.bondIntact[b] = m.bonds.status[b] == kBondIntact;
  pass_->inputsChanged();  // only these two changed on the host (surface updates upload the rest)
  const double lastLimit = st_.lastLimit = pass_->step(dt_);
  if (lastLimit < dt_ * (1 - 1e-12) && !scene_.thermal.allowAboveLimit) {
    std::ostringstream o;
    o.precision(4);
    o << "transport step " << st_.step << " (t = " << st_.time << " s): dt = " << dt_
      << " s is above the local stability limit " << lastLimit << " s; rerun with a smaller thermal.dt";
    throw SimulationError(o.str());
  }
  pass_->syncToHost();
  markCharOnset(st_);
  if (scene_.thermal.shrinkage) shrinkMechanics(sim);
  const ThermalSettings& t = scene_.thermal;
  if (areas_ && ((brokenTrigger_ && sim.breakEvents().size() - st_.surfaceBroken >= brokenTrigger_) ||
                 (t.surfaceUpdateInterval > 0 && st_.time - st_.surfaceTime >= t.surfaceUpdateInterval * (1 - 1e-12))))
    updateSurface(sim);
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
  st_.surfaceBroken = sim.breakEvents().size();
  st_.surfaceTime = st_.time;
  ++surfaceUpdates_;
  surfaceSeconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class T>
void CoupledTransport<T>::appendRow(std::vector<double>& row) {
  pass_->syncToHost();
  appendTransportRow(row, st_, transportTotals(st_), core_, st_.lastLimit);
}

template <class T>
std::vector<FieldRef> CoupledTransport<T>::snapshotFields() {
  pass_->syncToHost();
  std::vector<FieldRef> f = fields_.particle(st_);
  f.push_back({"char_onset_time", "s", &st_.charOnset});
  return f;
}

template <class T>
const TransportState* CoupledTransport<T>::state() {
  pass_->syncToHost();
  return &st_;
}

template <class T>
bool CoupledTransport<T>::conversionDone(double fraction) {
  pass_->syncToHost();
  const TransportTotals t = transportTotals(st_);
  if (t.biomass0 > 0) biomassFraction_ = t.biomass / t.biomass0;
  const bool drying = scene_.thermal.chemistry && scene_.thermal.laws.drying.enabled;
  return (t.moisture <= 0 || !drying) && t.biomass < fraction * t.biomass0;
}

template class CoupledTransport<double>;
template class CoupledTransport<float>;

}  // namespace pbpm
