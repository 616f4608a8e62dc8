#include "solver/timestep_estimate.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "solver/models/breakage.h"
#include "solver/models/timestep.h"
#include "solver/neighbor.h"

namespace pbpm {

std::string TimestepEstimate::describe() const {
  std::ostringstream o;
  o.precision(4);
  if (particle < 0) return "no critical time step (no free particle interacts)";
  o << "critical time step " << critical << " s (at particle " << particle << " with " << particleBonds
    << " bonds; bonds alone " << bondLimit << " s, contacts alone " << contactLimit << " s; Rayleigh time "
    << rayleigh << " s for information";
  if (rotationLimit < TimestepEstimate::kNone)
    o << "; rotation " << rotationLimit << " s (" << kMaxRotationPerStep << " rad per step at the fastest spin)";
  if (maxInitialOverlapRatio > 0) o << "; largest initial overlap " << maxInitialOverlapRatio << " of R*";
  o << ")";
  return o.str();
}

namespace {
// Per particle, the largest overlap (m) it has at the start with any other particle (bonded or
// not: contacts act on both) and with any wall; and the largest delta / R* over its particle pairs.
// The overlapping pairs are the solver's own neighbour list at zero skin.
template <class T>
void initialOverlaps(const State<T>& s, std::vector<double>& pairOverlap, std::vector<double>& wallOverlap,
                     double& maxRatio) {
  const ParticleArrays<T>& p = s.particles;
  const std::size_t n = p.size();
  pairOverlap.assign(n, 0.0);
  wallOverlap.assign(n, 0.0);
  maxRatio = 0;
  NeighbourList<T> overlapping;
  overlapping.build(n, p.position.data(), p.radius.data(), p.flags.data(), T(0));
  for (const ParticlePair& q : overlapping.pairs()) {
    const double ri = double(p.radius[q.i]), rj = double(p.radius[q.j]);
    const double o = ri + rj - norm(vec3Cast<double>(p.position[q.j]) - vec3Cast<double>(p.position[q.i]));
    if (!(o > 0)) continue;
    pairOverlap[q.i] = std::max(pairOverlap[q.i], o);
    pairOverlap[q.j] = std::max(pairOverlap[q.j], o);
    maxRatio = std::max(maxRatio, o * (ri + rj) / (ri * rj));
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!p.active(k)) continue;
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
      const WallPlane<T>& plane = s.walls.plane[w];
      const double o = double(p.radius[k]) - dot(vec3Cast<double>(p.position[k]) - vec3Cast<double>(plane.point),
                                                 vec3Cast<double>(plane.normal));
      wallOverlap[k] = std::max(wallOverlap[k], o);
    }
  }
}
}  // namespace

template <class T>
TimestepEstimate estimateTimestep(const State<T>& s, const ModelTables<T>& t, const Scene& scene) {
  const ParticleArrays<T>& p = s.particles;
  const BondArrays<T>& b = s.bonds;
  const std::size_t n = p.size();

  // Particle -> intact bond lists.
  std::vector<std::uint32_t> start(n + 1, 0), entry;
  for (std::size_t k = 0; k < b.size(); ++k)
    if (b.status[k] == kBondIntact) ++start[b.pair[k].i + 1], ++start[b.pair[k].j + 1];
  for (std::size_t k = 0; k < n; ++k) start[k + 1] += start[k];
  entry.resize(start[n]);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < b.size(); ++k)
      if (b.status[k] == kBondIntact) entry[fill[b.pair[k].i]++] = entry[fill[b.pair[k].j]++] = std::uint32_t(k);
  }

  const TimestepSettings& ts = scene.timestep;
  // The contact stiffness is taken at the larger of the assumed overlap (contact_overlap_ratio, or
  // the impact overlap) and the overlap the particle actually has at the start: a packing whose
  // overlaps exceed the assumption would otherwise be stepped above its limit.
  std::vector<double> pairOverlap, wallOverlap;
  double maxOverlapRatio = 0;
  initialOverlaps(s, pairOverlap, wallOverlap, maxOverlapRatio);
  const auto overlapFor = [&](double effMass, double effModulus, double effRadius, double actual) {
    double o = std::max(ts.contactOverlapRatio * effRadius, actual);
    if (ts.contactImpactVelocity > 0) o = std::max(o, hertzImpactOverlap(effMass, effModulus, effRadius, ts.contactImpactVelocity));
    return o;
  };

  struct Limit {
    double dt = TimestepEstimate::kNone, bond = TimestepEstimate::kNone, contact = TimestepEstimate::kNone;
    double rayleigh = TimestepEstimate::kNone, rotation = TimestepEstimate::kNone;
    std::int64_t particle = -1;
  };
  std::vector<Limit> perParticle(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 256), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      if (!p.free(k)) continue;
      Limit& out = perParticle[k];
      const double r = p.radius[k], m = p.mass[k], inertia = p.inertia[k];
      const double density = m / (4.0 / 3.0 * 3.14159265358979323846 * r * r * r);
      const ParticleMaterial& mat = scene.particleMaterials[p.material[k]];
      out.rayleigh = rayleighTimeStep(r, density, mat.youngsModulus / (2 * (1 + mat.poissonRatio)), mat.poissonRatio);

      Block6 bonds;
      for (std::uint32_t e = start[k]; e < start[k + 1]; ++e) {
        const std::uint32_t q = entry[e];
        const std::uint32_t other = b.pair[q].i == k ? b.pair[q].j : b.pair[q].i;
        const Vec3d d = vec3Cast<double>(p.position[other]) - vec3Cast<double>(p.position[k]);
        const double length = norm(d);
        const BondParams<double> par{double(t.bond[b.material[q]].youngsModulus), double(t.bond[b.material[q]].shearModulus), 0, 0};
        const BondStiffness<double> st = bondStiffness(par, double(b.radius[q]), double(b.restLength[q]));
        addSpringBlock(bonds, d / length, 0.5 * length, st.normal, st.shear, st.torsion, st.bending, 1 / m, 1 / inertia);
      }

      // One contact in the worst direction (any: the block is isotropic in its axis), times the
      // expected number of contacts; sphere-sphere with an equal partner, or sphere-wall.
      Block6 contact;
      double lambdaContact = 0, zeta = 0;
      const auto consider = [&](const ContactParams<T>& c, double effRadius, double effMass, double actual) {
        const double o = overlapFor(effMass, c.effModulus, effRadius, actual);
        Block6 one;
        addSpringBlock(one, {1, 0, 0}, r, hertzNormalStiffness<double>(c.effModulus, effRadius, o),
                       hertzTangentialStiffness<double>(c.effShearModulus, effRadius, o), 0, 0, 1 / m, 1 / inertia);
        const double l = largestEigenvalue(one);
        if (l > lambdaContact) lambdaContact = l, contact = one;
        zeta = std::max(zeta, 0.5 * double(c.dampingFactor));
      };
      if (scene.contacts.enabled) consider(t.pair(p.material[k], p.material[k]), 0.5 * r, 0.5 * m, pairOverlap[k]);
      for (std::size_t w = 0; w < s.walls.size(); ++w)
        consider(t.wallPair(s.walls.material[w], p.material[k]), r, m, wallOverlap[k]);
      Block6 all = bonds;
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) all.a[i][j] += ts.contactCoordination * contact.a[i][j];

      const double lambda = 2 * largestEigenvalue(all);
      const double lambdaBonds = 2 * largestEigenvalue(bonds);
      lambdaContact *= 2 * ts.contactCoordination;
      if (!(lambda > 0)) continue;
      out.dt = leapfrogCriticalStep(lambda, zeta * std::sqrt(std::min(1.0, lambdaContact / lambda)));
      if (lambdaBonds > 0) out.bond = leapfrogCriticalStep(lambdaBonds, 0.0);
      if (lambdaContact > 0) out.contact = leapfrogCriticalStep(lambdaContact, zeta);
      out.particle = std::int64_t(k);
      // Rotation: the leapfrog's rotation update is stable only while a particle turns less than
      // ~0.015-0.02 rad per step, whatever the stiffness (a fast-tumbling bonded pair breaks at 0.11
      // of the critical step at 1e5 rad/s); its own spin and, for a bonded neighbour, the pair's
      // angular rate |v_rel x d| / |d|^2.
      double spin = double(norm(p.angularVelocity[k]));
      for (std::uint32_t e = start[k]; e < start[k + 1]; ++e) {
        const std::uint32_t q = entry[e];
        const std::uint32_t other = b.pair[q].i == k ? b.pair[q].j : b.pair[q].i;
        const Vec3d d = vec3Cast<double>(p.position[other]) - vec3Cast<double>(p.position[k]);
        const Vec3d v = vec3Cast<double>(p.velocity[other]) - vec3Cast<double>(p.velocity[k]);
        const double d2 = dot(d, d);
        if (d2 > 0) spin = std::max(spin, norm(cross(v, d)) / d2);
      }
      if (spin > 0) out.rotation = kMaxRotationPerStep / spin;
      out.dt = std::min(out.dt, out.rotation);
    }
  });

  TimestepEstimate e;
  e.maxInitialOverlapRatio = maxOverlapRatio;
  for (std::size_t k = 0; k < n; ++k) {
    const Limit& l = perParticle[k];
    e.rayleigh = std::min(e.rayleigh, l.rayleigh);
    e.bondLimit = std::min(e.bondLimit, l.bond);
    e.contactLimit = std::min(e.contactLimit, l.contact);
    e.rotationLimit = std::min(e.rotationLimit, l.rotation);
    if (l.particle >= 0 && l.dt < e.critical) {
      e.critical = l.dt;
      e.particle = l.particle;
      e.particleBonds = start[k + 1] - start[k];
    }
  }
  return e;
}

template TimestepEstimate estimateTimestep<double>(const State<double>&, const ModelTables<double>&, const Scene&);
template TimestepEstimate estimateTimestep<float>(const State<float>&, const ModelTables<float>&, const Scene&);

}  // namespace pbpm
