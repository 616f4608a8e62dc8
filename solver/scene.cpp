#include "solver/scene.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"

namespace pbpm {

namespace {

std::string str(double v) {
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}
std::string str(const Vec3d& v) { return "(" + str(v.x) + ", " + str(v.y) + ", " + str(v.z) + ")"; }
bool finite(const Vec3d& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
constexpr double kInf = std::numeric_limits<double>::infinity();

// Throws "scene: <field> is <value>; expected <expected>".
[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& expected) {
  throw InputError("scene: " + field + " is " + value + "; expected " + expected);
}

bool inRange(double v, double lo, double hi, bool loOpen, bool hiOpen) {
  return std::isfinite(v) && (loOpen ? v > lo : v >= lo) && (hiOpen ? v < hi : v <= hi);
}
[[noreturn]] void failRange(double v, double lo, double hi, bool loOpen, bool hiOpen, const std::string& field) {
  std::string expected = (loOpen ? "in (" : "in [") + str(lo) + ", " + str(hi) + (hiOpen ? ")" : "]");
  if (hi == kInf) expected = (loOpen ? "> " : ">= ") + str(lo);
  fail(field, str(v), expected);
}
// Strings are built only on failure: a scene has ~10^5 particles.
void checkRange(double v, double lo, double hi, bool loOpen, bool hiOpen, const char* prefix, std::size_t index,
                const char* field) {
  if (!inRange(v, lo, hi, loOpen, hiOpen))
    failRange(v, lo, hi, loOpen, hiOpen, std::string(prefix) + "[" + std::to_string(index) + "]." + field);
}
void checkRange(double v, double lo, double hi, bool loOpen, bool hiOpen, const std::string& field) {
  if (!inRange(v, lo, hi, loOpen, hiOpen)) failRange(v, lo, hi, loOpen, hiOpen, field);
}
std::string name(const char* prefix, std::size_t index, const char* field) {
  return std::string(prefix) + "[" + std::to_string(index) + "]." + field;
}

}  // namespace

// The conversion settings (Sect. 2.3-2.6); field names as in ThermalSettings.
static void validateThermal(const Scene& s) {
  const ThermalSettings& t = s.thermal;
  if (!t.mechanics && !t.thermal) fail("thermal", "mechanics and thermal both off", "at least one physics module on");
  if (t.chemistry && !t.thermal) fail("thermal.chemistry", "on with thermal off", "thermal on (the kinetics need T)");
  if (t.shrinkage && !t.chemistry) fail("thermal.shrinkage", "on with chemistry off", "chemistry on (it follows mass loss)");
  if (!t.thermal) return;
  for (std::size_t p = 0; p < s.particles.size(); ++p)
    if (!(s.particles[p].externalArea < 0)) checkRange(s.particles[p].externalArea, 0, kInf, false, false, "particles", p, "externalArea");
  checkRange(t.dt, 0, kInf, false, false, "thermal.dt");
  checkRange(t.dtFractionOfLimit, 0, 1, true, false, "thermal.dtFractionOfLimit");
  checkRange(t.initialTemperature, 0, kInf, true, false, "thermal.initialTemperature");
  checkRange(t.moistureFraction, 0, 1, false, true, "thermal.moistureFraction");
  const ConversionLaws& L = t.laws;
  checkRange(L.species.constantHeatCapacity, 0, kInf, true, false, "thermal.laws.species.constantHeatCapacity");
  checkRange(L.species.moistureHeatCapacity, 0, kInf, true, false, "thermal.laws.species.moistureHeatCapacity");
  checkRange(L.species.biomassConductivity, 0, kInf, false, false, "thermal.laws.species.biomassConductivity");
  checkRange(L.species.charConductivity, 0, kInf, false, false, "thermal.laws.species.charConductivity");
  checkRange(L.external.bedTemperature, 0, kInf, true, false, "thermal.laws.external.bedTemperature");
  checkRange(L.external.convection, 0, kInf, false, false, "thermal.laws.external.convection");
  checkRange(L.external.emissivityBed, 0, 1, true, false, "thermal.laws.external.emissivityBed");
  checkRange(L.external.emissivitySurface, 0, 1, true, false, "thermal.laws.external.emissivitySurface");
  checkRange(L.drying.vaporizationTemperature, 0, kInf, true, false, "thermal.laws.drying.vaporizationTemperature");
  checkRange(L.drying.heat, 0, kInf, true, false, "thermal.laws.drying.heat");
  for (const auto& [v, f] : {std::pair{L.pyrolysis.charFrequency, "charFrequency"}, {L.pyrolysis.tarFrequency, "tarFrequency"},
                             {L.pyrolysis.gasFrequency, "gasFrequency"}, {L.pyrolysis.charActivation, "charActivation"},
                             {L.pyrolysis.tarActivation, "tarActivation"}, {L.pyrolysis.gasActivation, "gasActivation"}})
    checkRange(v, 0, kInf, false, false, std::string("thermal.laws.pyrolysis.") + f);
  checkRange(L.pyrolysis.heat, -kInf, kInf, false, false, "thermal.laws.pyrolysis.heat");
  checkRange(t.shrink.alpha, 0, 1, false, true, "thermal.shrink.alpha");
  if (t.shrinkage && !(L.pyrolysis.charFrequency > 0))
    fail("thermal.laws.pyrolysis.charFrequency", "0 with shrinkage on",
         "> 0 (without char a converted particle would shrink to nothing)");
  checkRange(t.surfaceUpdateInterval, 0, kInf, false, false, "thermal.surfaceUpdateInterval");
  checkRange(t.externalAreaTotal, 0, kInf, false, false, "thermal.externalAreaTotal");
  checkRange(t.surfaceVoxelSize, 0, kInf, true, false, "thermal.surfaceVoxelSize");
  checkRange(t.surfaceProbeDiameter, 0, kInf, true, false, "thermal.surfaceProbeDiameter");
  checkRange(t.shrink.initialPorosity, 0, 1, false, true, "thermal.shrink.initialPorosity");
}

void validateScene(const Scene& s) {
  if (s.particleMaterials.empty()) fail("particleMaterials", "empty", "at least one material");
  for (std::size_t k = 0; k < s.particleMaterials.size(); ++k) {
    const ParticleMaterial& m = s.particleMaterials[k];
    checkRange(m.density, 0, kInf, true, false, "particleMaterials", k, "density");
    checkRange(m.youngsModulus, 0, kInf, true, false, "particleMaterials", k, "youngsModulus");
    checkRange(m.poissonRatio, -1, 0.5, true, false, "particleMaterials", k, "poissonRatio");
  }
  for (std::size_t k = 0; k < s.bondMaterials.size(); ++k) {
    const BondMaterial& m = s.bondMaterials[k];
    checkRange(m.youngsModulus, 0, kInf, true, false, "bondMaterials", k, "youngsModulus");
    checkRange(m.poissonRatio, -1, 0.5, true, false, "bondMaterials", k, "poissonRatio");
    checkRange(m.normalStrength, 0, kInf, true, false, "bondMaterials", k, "normalStrength");
    checkRange(m.shearStrength, 0, kInf, true, false, "bondMaterials", k, "shearStrength");
  }
  for (const auto& [law, label] : {std::pair{&s.particleContact, "particleContact"}, std::pair{&s.wallContact, "wallContact"}}) {
    checkRange(law->restitution, 0, 1, true, false, std::string(label) + ".restitution");
    checkRange(law->friction, 0, kInf, false, false, std::string(label) + ".friction");
    checkRange(law->rollingFriction, 0, kInf, false, false, std::string(label) + ".rollingFriction");
  }

  const std::size_t n = s.particles.size();
  const std::size_t materials = s.particleMaterials.size();
  if (n >= std::numeric_limits<std::uint32_t>::max()) fail("particles", std::to_string(n) + " particles", "fewer than 2^32");
  for (std::size_t p = 0; p < n; ++p) {
    const ParticleSpec& q = s.particles[p];
    if (!finite(q.position)) fail(name("particles", p, "position"), str(q.position), "finite");
    checkRange(q.radius, 0, kInf, true, false, "particles", p, "radius");
    if (!finite(q.velocity)) fail(name("particles", p, "velocity"), str(q.velocity), "finite");
    if (!finite(q.angularVelocity)) fail(name("particles", p, "angularVelocity"), str(q.angularVelocity), "finite");
    if (q.material >= materials)
      fail(name("particles", p, "material"), std::to_string(q.material), "< " + std::to_string(materials) + " (particleMaterials)");
    checkRange(q.mass, 0, kInf, false, false, "particles", p, "mass");
    const Vec3d& x = q.position;
    const Box& b = s.domain;
    if (b.bounded() && !(x.x >= b.lo.x && x.x <= b.hi.x && x.y >= b.lo.y && x.y <= b.hi.y && x.z >= b.lo.z && x.z <= b.hi.z))
      fail(name("particles", p, "position"), str(x), "inside domain " + str(b.lo) + " - " + str(b.hi));
  }
  for (std::size_t k = 0; k < s.bonds.size(); ++k) {
    const BondSpec& q = s.bonds[k];
    if (!(q.i < n && q.j < n && q.i != q.j))
      fail(name("bonds", k, "i/j"), std::to_string(q.i) + ", " + std::to_string(q.j),
           "two different particle indices < " + std::to_string(n));
    checkRange(q.radius, 0, kInf, true, false, "bonds", k, "radius");
    checkRange(q.restLength, 0, kInf, false, false, "bonds", k, "restLength");
    if (q.material >= s.bondMaterials.size())
      fail(name("bonds", k, "material"), std::to_string(q.material),
           "< " + std::to_string(s.bondMaterials.size()) + " (bondMaterials)");
    if (!(norm(s.particles[q.j].position - s.particles[q.i].position) > 0))
      fail(name("bonds", k, "i/j"), "two particles at the same position", "distinct centres (the bond axis)");
  }
  if (s.walls.size() > static_cast<std::size_t>(kMaxWalls))
    fail("walls", std::to_string(s.walls.size()) + " walls", "at most " + std::to_string(kMaxWalls));
  for (std::size_t w = 0; w < s.walls.size(); ++w) {
    const WallSpec& q = s.walls[w];
    if (!finite(q.point)) fail(name("walls", w, "point"), str(q.point), "finite");
    // |n| must be finite too: [0, 0, 1e200] has an infinite norm and would normalize to zero
    if (!(finite(q.normal) && norm(q.normal) > 0 && std::isfinite(norm(q.normal))))
      fail(name("walls", w, "normal"), str(q.normal), "a finite non-zero vector of finite length (components below ~1e150)");
    if (!finite(q.velocity)) fail(name("walls", w, "velocity"), str(q.velocity), "finite");
    if (q.material >= materials)
      fail(name("walls", w, "material"), std::to_string(q.material), "< " + std::to_string(materials) + " (particleMaterials)");
    // A wall is a solid half-space: a centre behind it would be expelled violently at the start.
    const Vec3d nrm = q.normal / norm(q.normal);
    for (std::size_t p = 0; p < n; ++p) {
      const double dist = dot(s.particles[p].position - q.point, nrm);
      if (dist < 0)
        fail(name("walls", w, "point"), str(q.point),
             "a plane with every particle centre on its normal side (particle " + std::to_string(p) + " is " +
                 str(-dist) + " m behind it)");
    }
  }
  checkRange(s.endTime, 0, kInf, false, false, "endTime");
  if (!finite(s.gravity)) fail("gravity", str(s.gravity), "finite");
  checkRange(s.timestep.dt, 0, kInf, true, false, "timestep.dt");
  checkRange(s.timestep.contactOverlapRatio, 0, 1, true, false, "timestep.contactOverlapRatio");
  checkRange(s.timestep.massScaling, 1, kInf, false, false, "timestep.massScaling");
  checkRange(s.timestep.contactImpactVelocity, 0, kInf, false, false, "timestep.contactImpactVelocity");
  if (s.timestep.contactCoordination < 1)
    fail("timestep.contactCoordination", std::to_string(s.timestep.contactCoordination), ">= 1");
  if (s.damping.kind == DampingKind::Viscous)
    checkRange(s.damping.coefficient, 0, kInf, false, false, "damping.coefficient (viscous, 1/s)");
  if (s.damping.kind == DampingKind::Local) checkRange(s.damping.coefficient, 0, 1, false, true, "damping.coefficient (local)");
  checkRange(s.contacts.skin, 0, kInf, false, false, "contacts.skin");
  checkRange(s.blowup.energyRatio, 1, kInf, true, false, "blowup.energyRatio");
  checkRange(s.blowup.energyWarnRatio, 1, kInf, true, false, "blowup.energyWarnRatio");
  checkRange(s.blowup.maxStepOverRadius, 0, kInf, true, false, "blowup.maxStepOverRadius");
  if (s.blowup.energyCheckEvery < 1) fail("blowup.energyCheckEvery", std::to_string(s.blowup.energyCheckEvery), ">= 1");
  validateThermal(s);
}

}  // namespace pbpm
