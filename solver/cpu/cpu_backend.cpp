#include "solver/cpu/cpu_backend.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "solver/cpu/parallel.h"
#include "solver/cpu/simd.h"
#include "solver/models/breakage.h"
#include "solver/models/integrate.h"

namespace pbpm {

namespace {

using cpu::deterministicSum;
using cpu::parallelFor;
// Transient status bit of a bond that broke in the current step (cleared when it is recorded).
constexpr std::uint8_t kJustBroke = 0x80;

template <class T> Vec3<T> zero3() { return {T(0), T(0), T(0)}; }

struct Sums {
  double kinetic = 0, rotational = 0, power = 0, motion = 0, spin = 0;
  std::array<Vec3d, kMaxWalls> wall{};
  Sums& operator+=(const Sums& o) {
    kinetic += o.kinetic;
    rotational += o.rotational;
    power += o.power;
    motion = std::max(motion, o.motion);
    spin = std::max(spin, o.spin);
    for (int w = 0; w < kMaxWalls; ++w) wall[w] += o.wall[w];
    return *this;
  }
};

// Bonds [k0, k0 + N) at once in the law's type B (T, or float under mixed precision): the law on
// SIMD packs (solver/cpu/simd.h), lane by lane the scalar law bit for bit (tests/solver/test_simd),
// hence the CUDA kernel's. Every lane computes on its own bond's data (a lane past the end on the
// last bond's); only intact bonds store their springs and loads. Returns the bonds that broke.
template <class B, int N, class T>
std::uint64_t bondGroup(std::size_t k0, const ParticleArrays<T>& p, BondArrays<T>& b,
                        const std::vector<BondParams<B>>& params, B dt, std::vector<Vec3<B>>& force,
                        std::vector<Vec3<B>>& torqueI, std::vector<Vec3<B>>& torqueJ) {
  using P = cpu::Pack<B, N>;
  using L3 = cpu::Lanes3<B, N>;
  constexpr bool kMixed = !std::is_same_v<B, T>;
  static_assert(!kMixed || N % 2 == 0, "mixed precision forms the stretches on pairs of double lanes");
  const std::size_t nb = b.size();
  L3 xi, xj, vi, vj, wi, wj, hs, hb;
  alignas(16) B radius[N], rest[N], stretch[N] = {}, ht[N], e[N], g[N], sn[N], st[N];
  cpu::Lanes3<double, N> dd;  // mixed: the ends' difference in double
  alignas(16) double restD[N];
  for (int l = 0; l < N; ++l) {
    const std::size_t k = std::min(k0 + l, nb - 1);
    const auto [i, j] = b.pair[k];
    const BondParams<B>& q = params[b.material[k]];
    e[l] = q.youngsModulus, g[l] = q.shearModulus, sn[l] = q.normalStrength, st[l] = q.shearStrength;
    radius[l] = B(b.radius[k]), rest[l] = B(b.restLength[k]);
    if constexpr (kMixed) {  // mixedBond's inputs, its stretch formed for all lanes below
      const Vec3<T> d = p.position[j] - p.position[i];
      dd.set(l, d);
      restD[l] = double(rest[l]);
      xi.set(l, Vec3<B>{B(0), B(0), B(0)}), xj.set(l, vec3Cast<B>(d));
      vi.set(l, vec3Cast<B>(p.velocity[i])), vj.set(l, vec3Cast<B>(p.velocity[j]));
      wi.set(l, vec3Cast<B>(p.angularVelocity[i])), wj.set(l, vec3Cast<B>(p.angularVelocity[j]));
    } else {
      xi.set(l, p.position[i]), xj.set(l, p.position[j]), vi.set(l, p.velocity[i]), vj.set(l, p.velocity[j]);
      wi.set(l, p.angularVelocity[i]), wj.set(l, p.angularVelocity[j]);
    }
    hs.set(l, vec3Cast<B>(b.shearForce[k]));
    hb.set(l, vec3Cast<B>(b.bendingMoment[k]));
    ht[l] = B(b.torsionMoment[k]);
  }
  if constexpr (kMixed) {  // mixedStretch on pairs of double lanes (mixedBond's stretch, bit for bit)
    using D2 = cpu::Pack<double, 2>;
    for (int q = 0; q < N; q += 2) {
      const Vec3<D2> d{D2::load(dd.x + q), D2::load(dd.y + q), D2::load(dd.z + q)};
      const D2 s = mixedStretch(d, D2::load(restD + q));
      stretch[q] = B(s[0]), stretch[q + 1] = B(s[1]);
    }
  }
  BondHistory<P> h{hs.pack(), hb.pack(), P::load(ht)};
  const P pr = P::load(radius), ps = P::load(stretch);
  const BondLoad<P> load = bondUpdate(BondParams<P>{P::load(e), P::load(g), P::load(sn), P::load(st)}, pr,
                                      P::load(rest), BondEnds<P>{xi.pack(), xj.pack(), vi.pack(), vj.pack(), wi.pack(), wj.pack()},
                                      P(dt), h, kMixed ? &ps : nullptr);
  const BondStress<P> stress = bondStress(pr, load.normalForce, h);
  L3 f, ti, tj;
  f.unpack(load.forceJ), ti.unpack(load.torqueI), tj.unpack(load.torqueJ);
  hs.unpack(h.shearForce), hb.unpack(h.bendingMoment), h.torsionMoment.store(ht);
  alignas(16) B sigma[N], tau[N];
  stress.normal.store(sigma), stress.shear.store(tau);
  std::uint64_t broke = 0;
  for (int l = 0; l < N && k0 + l < nb; ++l) {
    const std::size_t k = k0 + l;
    if (b.status[k] != kBondIntact) {
      force[k] = torqueI[k] = torqueJ[k] = zero3<B>();
      continue;
    }
    b.shearForce[k] = vec3Cast<T>(hs.get(l));
    b.bendingMoment[k] = vec3Cast<T>(hb.get(l));
    b.torsionMoment[k] = T(ht[l]);
    const std::uint8_t mode = bondBreakage(params[b.material[k]], BondStress<B>{sigma[l], tau[l]});
    if (mode != kBondIntact) {
      b.status[k] = mode | kJustBroke;
      force[k] = torqueI[k] = torqueJ[k] = zero3<B>();
      ++broke;
      continue;
    }
    force[k] = f.get(l);
    torqueI[k] = ti.get(l);
    torqueJ[k] = tj.get(l);
  }
  return broke;
}

// Lanes per group: one SSE register of the law's type (two registers measured slower: bench/NOTES.md,
// session 13).
template <class B>
inline constexpr int kBondLanes = sizeof(B) == 4 ? 4 : 2;

}  // namespace

template <class T>
CpuBackend<T>::CpuBackend(State<T>& state, const ModelTables<T>& tables, const Scene& scene)
    : s_(state), tables_(tables), setup_(hostSetup(state, scene)) {
  const std::size_t n = s_.particles.size();
  const BondArrays<T>& b = s_.bonds;
  mixed_ = std::is_same_v<T, double> && scene.mixedPrecision;
  // The bond loads in the law's type (the gather adds them in T): float records under mixed
  // precision, as the CUDA backend's (half the bytes to write and read back).
  if (mixed_) {
    bondForceF_.resize(b.size());
    bondTorqueIF_.resize(b.size());
    bondTorqueJF_.resize(b.size());
    bondFloat_ = makeBondTable<float>(scene);
  } else {
    bondForce_.resize(b.size());
    bondTorqueI_.resize(b.size());
    bondTorqueJ_.resize(b.size());
  }
  leaving_.assign(n, 0);
}

template <class T>
void CpuBackend<T>::prime(StepStats& out) {
  out.broken.clear();
  out.removed.clear();
  moveWalls(s_, setup_);
  out.neighboursRebuilt = setup_.contacts && rebuildRequested_;
  if (out.neighboursRebuilt) rebuildNeighbours();
  bondLoads(T(0), out);
  if (setup_.contacts) pairLoads(T(0));
  gather(T(0), false, out);
}

template <class T>
void CpuBackend<T>::stateChanged() {
  rebuildRequested_ = true;
}

template <class T>
void CpuBackend<T>::step(StepStats& out) {
  out.broken.clear();
  out.removed.clear();
  out.neighboursRebuilt = false;
  ParticleArrays<T>& p = s_.particles;
  const T dt = T(setup_.dt), half = T(0.5 * setup_.dt);
  const DampingParams<T> damping = tables_.damping;
  const bool bounded = setup_.domain.bounded();
  const Vec3<T> lo = vec3Cast<T>(setup_.domain.lo), hi = vec3Cast<T>(setup_.domain.hi);
  const bool track = setup_.contacts && !rebuildRequested_;

  struct Drift {
    double maxDisp2 = 0, maxGrowth = 0;
    std::uint64_t leaving = 0;
    Drift& operator+=(const Drift& o) {
      maxDisp2 = std::max(maxDisp2, o.maxDisp2);
      maxGrowth = std::max(maxGrowth, o.maxGrowth);
      leaving += o.leaving;
      return *this;
    }
  };
  const Drift drift = deterministicSum<Drift>(p.size(), [&](std::size_t k, Drift& d) {
    if (!(p.flags[k] & kParticleActive)) return;
    if (!(p.flags[k] & kParticlePrescribed)) {
      p.velocity[k] = halfKick(p.velocity[k], p.force[k] + setup_.gravity * p.mass[k], T(1) / p.mass[k], half, damping, false);
      p.angularVelocity[k] = halfKick(p.angularVelocity[k], p.torque[k], T(1) / p.inertia[k], half, damping, false);
    }
    const Vec3<T> x = p.position[k] + p.velocity[k] * dt;
    p.position[k] = x;
    if (bounded && !(x.x >= lo.x && x.x <= hi.x && x.y >= lo.y && x.y <= hi.y && x.z >= lo.z && x.z <= hi.z)) {
      leaving_[k] = 1;
      ++d.leaving;
    }
    if (track) {
      d.maxDisp2 = std::max(d.maxDisp2, double(norm2(x - nl_.buildPositions()[k])));
      d.maxGrowth = std::max(d.maxGrowth, double(p.radius[k] - nl_.buildRadii()[k]));
    }
  });
  s_.time += setup_.dt;
  ++s_.step;
  moveWalls(s_, setup_);
  if (drift.leaving) removeLeaving(out);
  if (setup_.contacts && (rebuildRequested_ || nl_.stale(T(std::sqrt(drift.maxDisp2)), T(drift.maxGrowth)))) {
    rebuildNeighbours();
    out.neighboursRebuilt = true;
  }
  bondLoads(dt, out);
  if (setup_.contacts) pairLoads(dt);
  gather(dt, true, out);
}

template <class T>
void CpuBackend<T>::removeLeaving(StepStats& out) {
  ParticleArrays<T>& p = s_.particles;
  BondArrays<T>& b = s_.bonds;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!leaving_[k]) continue;
    leaving_[k] = 0;
    out.removed.push_back({s_.step, s_.time, static_cast<std::uint32_t>(k), vec3Cast<double>(p.position[k])});
    p.flags[k] &= static_cast<std::uint8_t>(~kParticleActive);
    p.velocity[k] = p.angularVelocity[k] = p.force[k] = p.torque[k] = zero3<T>();
    for (std::uint32_t e = setup_.bonds.start[k]; e < setup_.bonds.start[k + 1]; ++e) {
      const std::uint32_t bond = setup_.bonds.entry[e] >> 1;
      if (b.status[bond] != kBondIntact) continue;
      b.status[bond] = kBondParticleRemoved;
      const Vec3d mid = vec3Cast<double>(p.position[b.pair[bond].i] + p.position[b.pair[bond].j]) * 0.5;
      out.broken.push_back({s_.step, s_.time, bond, kBondParticleRemoved, mid});
    }
  }
  rebuildRequested_ = true;
}

template <class T>
void CpuBackend<T>::rebuildNeighbours() {
  ParticleArrays<T>& p = s_.particles;
  std::swap(previous_.pair, s_.contacts.pair);
  std::swap(previous_.shear, s_.contacts.shear);
  nl_.build(p.size(), p.position.data(), p.radius.data(), p.flags.data(), setup_.skin);
  const std::size_t m = nl_.pairCount();
  s_.contacts.pair.assign(nl_.pairs().begin(), nl_.pairs().end());
  s_.contacts.shear.resize(m);
  // History carried over by key: both lists are sorted by (i, j), so each particle's segment of
  // the new list is merged with its segment of the old one (the old list may be a checkpoint's:
  // its segments are counted here, not taken from the last build).
  const std::size_t n = p.size();
  previousStart_.assign(n + 1, 0);
  for (const ParticlePair& q : previous_.pair)
    if (q.i < n) ++previousStart_[q.i + 1];
  for (std::size_t i = 0; i < n; ++i) previousStart_[i + 1] += previousStart_[i];
  const std::vector<std::uint32_t>& own = nl_.ownedStart();
  parallelFor(n, [&](std::size_t i) {
    std::uint32_t a = previousStart_[i];
    const std::uint32_t aEnd = previousStart_[i + 1];
    for (std::uint32_t k = own[i]; k < own[i + 1]; ++k) {
      const std::uint32_t j = s_.contacts.pair[k].j;
      while (a < aEnd && previous_.pair[a].j < j) ++a;
      s_.contacts.shear[k] = (a < aEnd && previous_.pair[a].j == j) ? previous_.shear[a] : zero3<T>();
    }
  });
  pairForce_.resize(m);
  pairTorqueI_.resize(m);
  pairTorqueJ_.resize(m);
  rebuildRequested_ = false;
}

template <class T>
void CpuBackend<T>::bondLoads(T dt, StepStats& out) {
  const ParticleArrays<T>& p = s_.particles;
  BondArrays<T>& b = s_.bonds;
  const std::uint64_t broke = [&] {
    const auto grouped = [&]<class B>(const std::vector<BondParams<B>>& params, B dtB) {
      constexpr int N = kBondLanes<B>;
      return deterministicSum<std::uint64_t>((b.size() + N - 1) / N, [&](std::size_t grp, std::uint64_t& count) {
        if constexpr (std::is_same_v<B, T>)
          count += bondGroup<B, N>(grp * N, p, b, params, dtB, bondForce_, bondTorqueI_, bondTorqueJ_);
        else
          count += bondGroup<B, N>(grp * N, p, b, params, dtB, bondForceF_, bondTorqueIF_, bondTorqueJF_);
      });
    };
    if constexpr (std::is_same_v<T, double>)
      if (mixed_) return grouped(bondFloat_, float(dt));
    return grouped(tables_.bond, dt);
  }();
  if (!broke) return;
  for (std::size_t k = 0; k < b.size(); ++k) {
    if (!(b.status[k] & kJustBroke)) continue;
    b.status[k] &= static_cast<std::uint8_t>(~kJustBroke);
    const Vec3d mid = vec3Cast<double>(p.position[b.pair[k].i] + p.position[b.pair[k].j]) * 0.5;
    out.broken.push_back({s_.step, s_.time, static_cast<std::uint32_t>(k), b.status[k], mid});
  }
}

template <class T>
void CpuBackend<T>::pairLoads(T dt) {
  const ParticleArrays<T>& p = s_.particles;
  ContactHistory<T>& c = s_.contacts;
  parallelFor(c.size(), [&](std::size_t k) {
    const auto [i, j] = c.pair[k];
    const Sphere<T> a{p.position[i], p.velocity[i], p.angularVelocity[i], p.radius[i], p.mass[i], p.inertia[i]};
    const Sphere<T> bb{p.position[j], p.velocity[j], p.angularVelocity[j], p.radius[j], p.mass[j], p.inertia[j]};
    const PairLoad<T> load = sphereContact(tables_.pair(p.material[i], p.material[j]), a, bb, dt, c.shear[k]);
    pairForce_[k] = load.forceJ;
    pairTorqueI_[k] = load.torqueI;
    pairTorqueJ_[k] = load.torqueJ;
  });
}

template <class T>
void CpuBackend<T>::gather(T dt, bool kick, StepStats& out) {
  ParticleArrays<T>& p = s_.particles;
  const std::size_t walls = s_.walls.size();
  const T half = T(0.5 * setup_.dt);
  const DampingParams<T> damping = tables_.damping;
  const std::vector<std::uint32_t>& owned = nl_.ownedStart();
  const std::vector<std::uint32_t>& inStart = nl_.incomingStart();
  const std::vector<std::uint32_t>& in = nl_.incoming();
  const bool pairs = setup_.contacts;
  const Sums sums = deterministicSum<Sums>(p.size(), [&](std::size_t k, Sums& acc) {
    if (!(p.flags[k] & kParticleActive)) return;
    Vec3<T> f = zero3<T>(), t = zero3<T>();
    // The bond loads in CSR order, each widened to T (the law's float loads under mixed precision).
    const auto addBonds = [&](const auto& force, const auto& torqueI, const auto& torqueJ) {
      for (std::uint32_t e = setup_.bonds.start[k]; e < setup_.bonds.start[k + 1]; ++e) {
        const std::uint32_t bond = setup_.bonds.entry[e] >> 1;
        if (setup_.bonds.entry[e] & 1u) {
          f += vec3Cast<T>(force[bond]);
          t += vec3Cast<T>(torqueJ[bond]);
        } else {
          f -= vec3Cast<T>(force[bond]);
          t += vec3Cast<T>(torqueI[bond]);
        }
      }
    };
    if (mixed_) addBonds(bondForceF_, bondTorqueIF_, bondTorqueJF_);
    else addBonds(bondForce_, bondTorqueI_, bondTorqueJ_);
    if (pairs) {
      for (std::uint32_t q = owned[k]; q < owned[k + 1]; ++q) {
        f -= pairForce_[q];
        t += pairTorqueI_[q];
      }
      for (std::uint32_t e = inStart[k]; e < inStart[k + 1]; ++e) {
        f += pairForce_[in[e]];
        t += pairTorqueJ_[in[e]];
      }
    }
    if (walls) {
      const Sphere<T> sphere{p.position[k], p.velocity[k], p.angularVelocity[k], p.radius[k], p.mass[k], p.inertia[k]};
      for (std::size_t w = 0; w < walls; ++w) {
        const WallLoad<T> load = wallContact(tables_.wallPair(s_.walls.material[w], p.material[k]), s_.walls.plane[w],
                                             sphere, dt, s_.wallShear[k * walls + w]);
        f += load.force;
        t += load.torque;
        acc.wall[w] -= vec3Cast<double>(load.force);
      }
    }
    p.force[k] = f;
    p.torque[k] = t;
    if (p.flags[k] & kParticlePrescribed) {
      acc.power += std::fabs(double(dot(f, p.velocity[k]) + dot(t, p.angularVelocity[k])));
      return;
    }
    const Vec3<T> weight = setup_.gravity * p.mass[k];
    if (kick) {
      p.velocity[k] = halfKick(p.velocity[k], f + weight, T(1) / p.mass[k], half, damping, true);
      p.angularVelocity[k] = halfKick(p.angularVelocity[k], t, T(1) / p.inertia[k], half, damping, true);
    }
    const double rot = 0.5 * double(p.inertia[k]) * double(norm2(p.angularVelocity[k]));
    acc.kinetic += 0.5 * double(p.mass[k]) * double(norm2(p.velocity[k])) + rot;
    acc.rotational += rot;
    acc.power += std::fabs(double(dot(weight, p.velocity[k])));
    acc.motion = std::max(acc.motion, double(norm2(p.velocity[k])) / (double(p.radius[k]) * double(p.radius[k])));
    acc.spin = std::max(acc.spin, double(norm2(p.angularVelocity[k])));
  });
  out.kineticEnergy = sums.kinetic;
  out.rotationalEnergy = sums.rotational;
  out.inputPower = sums.power;
  out.maxStepOverRadius = std::sqrt(sums.motion) * setup_.dt;
  out.maxRotationPerStep = std::sqrt(sums.spin) * setup_.dt;
  for (std::size_t w = 0; w < walls; ++w) {
    out.wallForce[w] = sums.wall[w];
    out.inputPower += std::fabs(dot(sums.wall[w], setup_.wallVelocity[w]));
  }
}

template <class T>
Energies CpuBackend<T>::energies() {
  const ParticleArrays<T>& p = s_.particles;
  const BondArrays<T>& b = s_.bonds;
  const ContactHistory<T>& c = s_.contacts;
  const std::size_t walls = s_.walls.size();
  struct E {
    double tr = 0, rot = 0, bond = 0, contact = 0;
    E& operator+=(const E& o) {
      tr += o.tr, rot += o.rot, bond += o.bond, contact += o.contact;
      return *this;
    }
  };
  const E ep = deterministicSum<E>(p.size(), [&](std::size_t k, E& e) {
    if (!p.free(k)) return;
    e.tr += 0.5 * double(p.mass[k]) * double(norm2(p.velocity[k]));
    e.rot += 0.5 * double(p.inertia[k]) * double(norm2(p.angularVelocity[k]));
    for (std::size_t w = 0; w < walls; ++w) {
      const WallPlane<T>& plane = s_.walls.plane[w];
      const T overlap = p.radius[k] - dot(p.position[k] - plane.point, plane.normal);
      if (overlap > T(0))
        e.contact += double(hertzElasticEnergy(tables_.wallPair(s_.walls.material[w], p.material[k]), p.radius[k],
                                               overlap, s_.wallShear[k * walls + w]));
    }
  });
  const E eb = deterministicSum<E>(b.size(), [&](std::size_t k, E& e) {
    if (b.status[k] != kBondIntact) return;
    const Vec3<T> d = p.position[b.pair[k].j] - p.position[b.pair[k].i];
    if (mixed_) {  // the law's own stretch (double, rounded) and springs (float)
      const BondHistory<float> h{vec3Cast<float>(b.shearForce[k]), vec3Cast<float>(b.bendingMoment[k]),
                                 float(b.torsionMoment[k])};
      const float rest = float(b.restLength[k]);
      e.bond += double(bondElasticEnergyOfStretch(bondFloat_[b.material[k]], float(b.radius[k]), rest,
                                                  float(mixedStretch(vec3Cast<double>(d), double(rest))), h));
      return;
    }
    e.bond += double(bondElasticEnergy(tables_.bond[b.material[k]], b.radius[k], b.restLength[k], norm(d), b.history(k)));
  });
  const E ec = !setup_.contacts ? E{} : deterministicSum<E>(c.size(), [&](std::size_t k, E& e) {
    const auto [i, j] = c.pair[k];
    const T overlap = p.radius[i] + p.radius[j] - norm(p.position[j] - p.position[i]);
    if (!(overlap > T(0))) return;
    const T effRadius = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
    e.contact += double(hertzElasticEnergy(tables_.pair(p.material[i], p.material[j]), effRadius, overlap, c.shear[k]));
  });
  return {ep.tr, ep.rot, eb.bond, ep.contact + ec.contact};
}

template class CpuBackend<double>;
template class CpuBackend<float>;

}  // namespace pbpm
