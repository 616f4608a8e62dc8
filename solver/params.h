#pragma once
// Host-side derivation of the constants the laws use (STYLE.md: derived constants computed once).
// Tables are plain vectors of the plain parameter structs, indexed by material, so a CUDA backend
// copies them to the device as they are.
#include <cstddef>
#include <vector>

#include "solver/models/bond.h"
#include "solver/models/hertz_mindlin.h"
#include "solver/models/integrate.h"
#include "solver/scene.h"

namespace pbpm {

template <class T>
BondParams<T> makeBondParams(const BondMaterial& m) {
  return {T(m.youngsModulus), T(m.youngsModulus / (2.0 * (1.0 + m.poissonRatio))), T(m.normalStrength),
          T(m.shearStrength)};
}

// E* and G* of two materials (Hertz and Mindlin), beta from the law's restitution.
template <class T>
ContactParams<T> makeContactParams(const ParticleMaterial& a, const ParticleMaterial& b, const ContactLaw& law) {
  const auto invE = [](const ParticleMaterial& m) { return (1.0 - m.poissonRatio * m.poissonRatio) / m.youngsModulus; };
  const auto invG = [](const ParticleMaterial& m) {
    return 2.0 * (2.0 - m.poissonRatio) * (1.0 + m.poissonRatio) / m.youngsModulus;
  };
  const double beta = restitutionBeta(law.restitution);
  return {T(1.0 / (invE(a) + invE(b))), T(1.0 / (invG(a) + invG(b))), T(2.0 * std::sqrt(5.0 / 6.0) * -beta),
          T(law.friction),  T(law.rollingFriction),  law.clampAttraction, law.tangentialDamping};
}

template <class T>
struct ModelTables {
  std::size_t materials = 0;
  std::vector<BondParams<T>> bond;         // per bond material
  std::vector<ContactParams<T>> particle;  // [a * materials + b]
  std::vector<ContactParams<T>> wall;      // [wall material * materials + particle material]
  DampingParams<T> damping{DampingKind::None, T(0)};

  const ContactParams<T>& pair(std::size_t a, std::size_t b) const { return particle[a * materials + b]; }
  const ContactParams<T>& wallPair(std::size_t w, std::size_t p) const { return wall[w * materials + p]; }
};

// The bond constants per bond material in the law's type B (T, or float under mixed precision).
template <class B>
std::vector<BondParams<B>> makeBondTable(const Scene& s) {
  std::vector<BondParams<B>> t;
  for (const BondMaterial& m : s.bondMaterials) t.push_back(makeBondParams<B>(m));
  return t;
}

template <class T>
ModelTables<T> makeModelTables(const Scene& s) {
  ModelTables<T> t;
  t.materials = s.particleMaterials.size();
  t.bond = makeBondTable<T>(s);
  for (const ParticleMaterial& a : s.particleMaterials)
    for (const ParticleMaterial& b : s.particleMaterials) {
      t.particle.push_back(makeContactParams<T>(a, b, s.particleContact));
      t.wall.push_back(makeContactParams<T>(a, b, s.wallContact));
    }
  t.damping = {s.damping.kind, T(s.damping.coefficient)};
  return t;
}

}  // namespace pbpm
