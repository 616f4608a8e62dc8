#include "solver/conversion/transport.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/error.h"
#include "solver/cpu/parallel.h"
#include "solver/models/conduction.h"
#include "solver/models/particle_conversion.h"
#include "solver/models/shrinkage.h"

namespace pbpm {
namespace {

using cpu::deterministicSum;
using cpu::parallelFor;
constexpr double kPi = 3.14159265358979323846;

double bondDistance(const TransportState& s, std::size_t b, bool mechanics) {
  if (mechanics) return norm(s.position[s.pair[b].j] - s.position[s.pair[b].i]);
  return s.bondLength[b];
}

}  // namespace

TransportState makeTransportState(const Scene& scene) {
  TransportState s;
  const std::size_t n = scene.particles.size(), m = scene.bonds.size();
  const ThermalSettings& t = scene.thermal;
  s.temperature.assign(n, t.initialTemperature);
  s.moisture.resize(n);
  s.biomass.resize(n);
  s.charMass.assign(n, 0.0);
  s.charOnset.assign(n, -1.0);
  s.porosity.assign(n, t.shrink.initialPorosity);
  s.radius.resize(n);
  s.externalArea.resize(n);
  s.mass0.resize(n);
  s.moisture0.resize(n);
  s.biomass0.resize(n);
  s.radius0.resize(n);
  s.area0.resize(n);
  s.position.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const ParticleSpec& q = scene.particles[k];
    const double mass = particleMass(scene, q);
    s.mass0[k] = mass;
    s.moisture0[k] = s.moisture[k] = t.moistureFraction * mass;
    s.biomass0[k] = s.biomass[k] = mass - s.moisture[k];
    s.radius0[k] = s.radius[k] = q.radius;
    double area = q.externalArea < 0 ? 0.0 : q.externalArea;
    if (t.areaSource == AreaSource::Sphere) area = 4.0 * kPi * q.radius * q.radius;
    s.area0[k] = s.externalArea[k] = area;
    s.position[k] = q.position;
  }
  if (t.externalAreaTotal > 0) {
    double sum = 0;
    for (double a : s.area0) sum += a;
    if (!(sum > 0))
      throw InputError("scene: thermal.external_area_total is set but no particle has an external area to scale");
    s.areaScale = t.externalAreaTotal / sum;
    for (std::size_t k = 0; k < n; ++k) s.area0[k] = s.externalArea[k] = s.area0[k] * s.areaScale;
  }
  s.pair.resize(m);
  s.bondRadius0.resize(m);
  s.bondLength0.resize(m);
  s.bondIntact.assign(m, 1);
  for (std::size_t b = 0; b < m; ++b) {
    const BondSpec& q = scene.bonds[b];
    s.pair[b] = {q.i, q.j};
    s.bondRadius0[b] = q.radius;
    s.bondLength0[b] = norm(scene.particles[q.j].position - scene.particles[q.i].position);
  }
  s.bondRadius = s.bondRadius0;
  s.bondLength = s.bondLength0;
  return s;
}

TransportTotals transportTotals(const TransportState& s) {
  struct Acc {
    double mass = 0, mass0 = 0, moisture = 0, biomass = 0, charMass = 0, biomass0 = 0, area = 0, sumT = 0, surfT = 0;
    double volume = 0, surfN = 0;
    double minT = std::numeric_limits<double>::infinity(), maxT = -std::numeric_limits<double>::infinity();
    Acc& operator+=(const Acc& o) {
      mass += o.mass, mass0 += o.mass0, moisture += o.moisture, biomass += o.biomass, charMass += o.charMass;
      biomass0 += o.biomass0, area += o.area, sumT += o.sumT, surfT += o.surfT, volume += o.volume, surfN += o.surfN;
      minT = std::min(minT, o.minT), maxT = std::max(maxT, o.maxT);
      return *this;
    }
  };
  const Acc a = deterministicSum<Acc>(s.size(), [&](std::size_t k, Acc& c) {
    c.mass += s.moisture[k] + s.biomass[k] + s.charMass[k];
    c.mass0 += s.mass0[k];
    c.moisture += s.moisture[k];
    c.biomass += s.biomass[k];
    c.charMass += s.charMass[k];
    c.biomass0 += s.biomass0[k];
    c.area += s.externalArea[k];
    c.sumT += s.temperature[k];
    c.volume += 4.0 / 3.0 * kPi * s.radius[k] * s.radius[k] * s.radius[k];
    c.minT = std::min(c.minT, s.temperature[k]);
    c.maxT = std::max(c.maxT, s.temperature[k]);
    if (s.externalArea[k] > 0) c.surfT += s.temperature[k], c.surfN += 1;
  });
  TransportTotals t;
  t.mass = a.mass, t.mass0 = a.mass0, t.moisture = a.moisture, t.biomass = a.biomass, t.charMass = a.charMass;
  t.biomass0 = a.biomass0, t.externalArea = a.area, t.volume = a.volume;
  const double n = double(s.size());
  t.meanTemperature = n > 0 ? a.sumT / n : 0;
  t.minTemperature = n > 0 ? a.minT : 0;
  t.maxTemperature = n > 0 ? a.maxT : 0;
  t.surfaceTemperature = a.surfN > 0 ? a.surfT / a.surfN : std::numeric_limits<double>::quiet_NaN();
  return t;
}

std::size_t coreParticle(const TransportState& s) {
  Vec3d c{0, 0, 0};
  for (const Vec3d& x : s.position) c += x;
  if (s.size()) c = c / double(s.size());
  std::size_t best = 0;
  double d2 = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < s.size(); ++k)
    if (const double d = norm2(s.position[k] - c); d < d2) d2 = d, best = k;
  return best;
}

std::string TransportLimit::describe() const {
  char b[160];
  std::snprintf(b, sizeof b, "explicit transport stability limit %.4g s (C / (sum G + A h) of particle %lld)", dt,
                static_cast<long long>(particle));
  return b;
}

TransportLimit transportLimit(const TransportState& s, const Scene& scene) {
  const ThermalSettings& t = scene.thermal;
  const ConversionLaws& L = t.laws;
  const double hBed = externalHtc(L.external, std::max(L.external.bedTemperature, t.initialTemperature));
  // Full conversion: char yield of the kinetics at the bed temperature (the lowest a heating
  // particle reaches: the char share of the rates falls with T), shrunk with Eqs. 33-35.
  // The char share of the rates is monotone in T between T0 and T_bed (one exponential ratio per
  // pair of activation energies): its minimum over the run is at one end.
  const auto charShare = [&](double T) {
    const PyrolysisRates r = pyrolysisRates(L.pyrolysis, T);
    return r.total() > 0 ? r.toChar / r.total() : 1.0;
  };
  const double yield = std::min(charShare(L.external.bedTemperature), charShare(t.initialTemperature));
  std::vector<double> scale(s.size(), 1.0);
  if (t.shrinkage)
    for (std::size_t k = 0; k < s.size(); ++k) {
      const double charMass = yield * s.biomass0[k];
      const double phi = particlePorosity(t.shrink, s.mass0[k], s.moisture0[k], s.biomass0[k], 0.0, 0.0);
      scale[k] = shrunkRadius(t.shrink, 1.0, s.mass0[k], charMass, phi);
    }
  TransportLimit out;
  for (int stage = 0; stage < (t.chemistry ? 2 : 1); ++stage) {
    std::vector<double> g(s.size(), 0.0);
    for (std::size_t b = 0; b < s.bonds(); ++b) {
      if (!s.bondIntact[b]) continue;
      const auto [i, j] = s.pair[b];
      double ki, kj, radius = s.bondRadius[b], length = s.bondLength[b];
      if (stage == 0) {
        ki = particleConductivity(L.species, s.biomass[i], s.charMass[i]);
        kj = particleConductivity(L.species, s.biomass[j], s.charMass[j]);
      } else {
        ki = kj = L.species.charConductivity;  // all dry mass is char
        const double f = bondShrinkFactor(scale[i] * s.radius0[i], scale[j] * s.radius0[j], s.radius0[i], s.radius0[j]);
        radius = s.bondRadius0[b] * f;
        length = s.bondLength0[b] * f;
      }
      const double G = bondConductance(ki, kj, radius, length);
      g[i] += G;
      g[j] += G;
    }
    for (std::size_t k = 0; k < s.size(); ++k) {
      double C, area = s.externalArea[k];
      if (stage == 0) {
        C = particleHeatCapacity(L.species, s.moisture[k], s.biomass[k], s.charMass[k], s.temperature[k]);
        // The heat capacity falls as the particle heats only for char; take the smaller of now and T_bed.
        C = std::min(C, particleHeatCapacity(L.species, s.moisture[k], s.biomass[k], s.charMass[k], L.external.bedTemperature));
      } else {
        const double charMass = yield * s.biomass0[k];
        C = particleHeatCapacity(L.species, 0.0, 0.0, charMass, L.external.bedTemperature);
        area = s.area0[k] * scale[k] * scale[k];
      }
      const double dt = transportStepLimit(C, g[k], area, hBed);
      if (dt < out.dt) out.dt = dt, out.particle = static_cast<std::int64_t>(k);
    }
  }
  return out;
}

ConversionLaws transportLaws(const Scene& scene) {
  ConversionLaws laws = scene.thermal.laws;
  laws.chemistry = scene.thermal.chemistry;
  laws.drying.enabled = laws.drying.enabled && scene.thermal.chemistry;
  return laws;
}

std::unique_ptr<TransportStepper> makeCpuTransport(TransportState& state, const Scene& scene) {
  return std::make_unique<TransportPass>(state, scene);
}

TransportPass::TransportPass(TransportState& state, const Scene& scene)
    : s_(state),
      laws_(transportLaws(scene)),
      shrink_(scene.thermal.shrink),
      chemistry_(scene.thermal.chemistry),
      shrinkage_(scene.thermal.shrinkage),
      mechanics_(scene.thermal.mechanics),
      inc_(bondIncidence(state.pair, state.size())) {
  conductance_.assign(state.bonds(), 0.0);
  conductivity_.assign(state.size(), 0.0);
  nextT_.assign(state.size(), 0.0);
}

double TransportPass::step(double dt) {
  TransportState& s = s_;
  // Each particle's k once (the same value the bond law would compute twice per bond).
  parallelFor(s.size(), [&](std::size_t k) { conductivity_[k] = particleConductivity(laws_.species, s.biomass[k], s.charMass[k]); });
  parallelFor(s.bonds(), [&](std::size_t b) {
    if (!s.bondIntact[b]) {
      conductance_[b] = 0.0;
      return;
    }
    const auto [i, j] = s.pair[b];
    conductance_[b] = bondConductance(conductivity_[i], conductivity_[j], s.bondRadius[b], bondDistance(s, b, mechanics_));
  });
  struct Acc {
    double heatIn = 0, sensible = 0, latent = 0, reaction = 0, evaporated = 0, volatiles = 0;
    double limit = 1e300;
    Acc& operator+=(const Acc& o) {
      heatIn += o.heatIn, sensible += o.sensible, latent += o.latent, reaction += o.reaction;
      evaporated += o.evaporated, volatiles += o.volatiles, limit = std::min(limit, o.limit);
      return *this;
    }
  };
  const Acc a = deterministicSum<Acc>(s.size(), [&](std::size_t k, Acc& acc) {
    const double T = s.temperature[k];
    double q = 0, g = 0;
    for (std::uint32_t e = inc_.start[k]; e < inc_.start[k + 1]; ++e) {
      const std::uint32_t b = inc_.entry[e] >> 1;
      const std::uint32_t other = (inc_.entry[e] & 1u) ? s.pair[b].i : s.pair[b].j;
      q += bondHeatFlow(conductance_[b], T, s.temperature[other]);
      g += conductance_[b];
    }
    ConversionFlows f;
    const ParticleThermo out =
        conversionStep(laws_, {T, s.moisture[k], s.biomass[k], s.charMass[k]}, s.externalArea[k], q, dt, f);
    acc.limit = std::min(acc.limit, transportStepLimit(f.heatCapacity, g, s.externalArea[k], f.htc));
    nextT_[k] = out.temperature;
    s.moisture[k] = out.moisture;
    s.biomass[k] = out.biomass;
    s.charMass[k] = out.charMass;
    acc.heatIn += f.heatIn;
    acc.sensible += f.sensible;
    acc.latent += f.latent;
    acc.reaction += f.reaction;
    acc.evaporated += f.evaporated;
    acc.volatiles += f.volatiles;
  });
  s.temperature.swap(nextT_);
  s.heatIn += a.heatIn;
  s.sensible += a.sensible;
  s.latent += a.latent;
  s.reaction += a.reaction;
  s.evaporated += a.evaporated;
  s.volatiles += a.volatiles;
  s.time += dt;
  ++s.step;
  if (shrinkage_) shrink();
  return a.limit;
}

void TransportPass::shrink() {
  TransportState& s = s_;
  parallelFor(s.size(), [&](std::size_t k) {
    const double mass = s.moisture[k] + s.biomass[k] + s.charMass[k];
    const double phi = particlePorosity(shrink_, s.mass0[k], s.moisture0[k], s.biomass0[k], s.moisture[k], s.biomass[k]);
    const double r = shrunkRadius(shrink_, s.radius0[k], s.mass0[k], mass, phi);
    s.porosity[k] = phi;
    s.externalArea[k] = s.area0[k] * (r / s.radius0[k]) * (r / s.radius0[k]);
    s.radius[k] = r;
  });
  parallelFor(s.bonds(), [&](std::size_t b) {
    const auto [i, j] = s.pair[b];
    const double f = bondShrinkFactor(s.radius[i], s.radius[j], s.radius0[i], s.radius0[j]);
    s.bondRadius[b] = s.bondRadius0[b] * f;
    s.bondLength[b] = s.bondLength0[b] * f;
  });
}

void markCharOnset(TransportState& st) {
  if (st.charOnset.size() != st.size()) st.charOnset.assign(st.size(), -1.0);
  for (std::size_t k = 0; k < st.size(); ++k) {
    if (!(st.charOnset[k] >= 0) && charOnsetReached(st.moisture[k], st.biomass[k], st.charMass[k])) st.charOnset[k] = st.time;
  }
}

OnsetStatistic breakagesAfterCharOnset(const TransportState& st, const std::vector<std::uint32_t>& bond,
                                       const std::vector<double>& time, double window) {
  OnsetStatistic s;
  for (std::size_t e = 0; e < bond.size(); ++e) {
    const ParticlePair p = st.pair.at(bond[e]);
    const double a = st.charOnset.at(p.i), b = st.charOnset.at(p.j);
    const double onset = a < 0 ? b : b < 0 ? a : std::min(a, b);
    ++s.breakages;
    if (onset < 0 || time[e] < onset) ++s.beforeOnset;
    else if (time[e] - onset <= window) ++s.withinWindow;
  }
  return s;
}

}  // namespace pbpm
