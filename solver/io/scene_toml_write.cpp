#include "solver/io/scene_toml.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

// The resolved scene as TOML (resolvedSceneToml): every setting with its value, numbers in shortest
// round-trip form, so that parseSceneText() reads back exactly the same scene.
namespace pbpm {
namespace {

// Shortest text that reads back as exactly v (TOML spells the specials inf / nan and needs a '.'
// or an exponent in a float).
std::string num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') o += '\\', o += ch;
    else if (u < 0x20 || u == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", u);
      o += b;
    } else o += ch;
  }
  return o + "\"";
}
std::string vec(const Vec3d& v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }
const char* boolText(bool b) { return b ? "true" : "false"; }

void law(std::ostream& o, const char* name, const ContactLaw& l) {
  o << "\n[contact." << name << "]\nrestitution = " << num(l.restitution) << "\nfriction = " << num(l.friction)
    << "\nrolling_friction = " << num(l.rollingFriction) << "\nclamp_attraction = " << boolText(l.clampAttraction)
    << "\ntangential_damping = " << boolText(l.tangentialDamping) << "\n";
}

}  // namespace

std::string resolvedSceneToml(const RunConfig& c) {
  const Scene& s = c.scene;
  std::ostringstream o;
  o << "# Resolved scene (bpm-run): every setting with its value, SI units.\nformat_version = " << kSceneFormatVersion
    << "\n";
  if (!c.title.empty()) o << "title = " << quote(c.title) << "\n";
  const ThermalSettings& t = s.thermal;
  o << "\n[physics]\nmechanics = " << boolText(t.mechanics) << "\nthermal = " << boolText(t.thermal)
    << "\nchemistry = " << boolText(t.chemistry) << "\ndrying = " << boolText(t.laws.drying.enabled)
    << "\nshrinkage = " << boolText(t.shrinkage) << "\nparticle_contacts = " << boolText(s.contacts.enabled)
    << "\ngravity = " << vec(s.gravity) << "\n";
  if (t.thermal) {
    const ConversionLaws& L = t.laws;
    o << "\n[thermal]\n";
    if (t.dt > 0) o << "dt = " << num(t.dt) << "\n";
    else o << "dt_fraction_of_limit = " << num(t.dtFractionOfLimit) << "\n";
    o << "allow_above_limit = " << boolText(t.allowAboveLimit) << "\ninitial_temperature = " << num(t.initialTemperature)
      << "\nmoisture_fraction = " << num(t.moistureFraction) << "\nbed_temperature = " << num(L.external.bedTemperature)
      << "\nconvection = " << num(L.external.convection) << "\nradiation = " << boolText(L.external.radiation)
      << "\nbed_emissivity = " << num(L.external.emissivityBed)
      << "\nsurface_emissivity = " << num(L.external.emissivitySurface) << "\nheat_capacity = "
      << (L.species.heatCapacity == HeatCapacityLaw::Table1 ? std::string("\"table1\"") : num(L.species.constantHeatCapacity))
      << (L.species.heatCapacity == HeatCapacityLaw::Table1
              ? "\nmoisture_heat_capacity = " + num(L.species.moistureHeatCapacity)
              : std::string())
      << "\nbiomass_conductivity = " << num(L.species.biomassConductivity)
      << "\nchar_conductivity = " << num(L.species.charConductivity) << "\nexternal_area = "
      << (t.areaSource == AreaSource::Sphere   ? "\"sphere\""
          : t.areaSource == AreaSource::Detect ? "\"detect\""
                                               : "\"structure\"")
      << "\nexternal_area_total = " << num(t.externalAreaTotal)
      << "\nsurface_update_broken_bonds = " << t.surfaceUpdateBrokenBonds
      << "\nsurface_update_broken_fraction = " << num(t.surfaceUpdateBrokenFraction)
      << "\nsurface_update_interval = " << num(t.surfaceUpdateInterval)
      << "\nsurface_update_lag = " << t.surfaceUpdateLag
      << "\nsurface_voxel_size = " << num(t.surfaceVoxelSize)
      << "\nsurface_probe_diameter = " << num(t.surfaceProbeDiameter) << "\n";
    if (t.chemistry) {
      const PyrolysisParams& k = L.pyrolysis;
      o << "\n[chemistry]\nvaporization_temperature = " << num(L.drying.vaporizationTemperature)
        << "\ndrying_heat = " << num(L.drying.heat) << "\ndevolatilization_heat = " << num(k.heat)
        << "\nchar_frequency = " << num(k.charFrequency) << "\nchar_activation = " << num(k.charActivation)
        << "\ntar_frequency = " << num(k.tarFrequency) << "\ntar_activation = " << num(k.tarActivation)
        << "\ngas_frequency = " << num(k.gasFrequency) << "\ngas_activation = " << num(k.gasActivation) << "\n";
    }
    if (t.shrinkage)
      o << "\n[shrinkage]\nalpha = " << num(t.shrink.alpha) << "\ninitial_porosity = " << num(t.shrink.initialPorosity)
        << "\n";
  }
  o << "\n[time]\n";
  if (c.dtFractionOfCritical) o << "dt_fraction_of_critical = " << num(*c.dtFractionOfCritical) << "\n";
  else if (t.mechanics) o << "dt = " << num(s.timestep.dt) << "\n";
  o << "allow_above_critical = " << boolText(s.timestep.allowAboveCritical) << "\nend_time = " << num(c.stop.endTime)
    << "\ncontact_overlap_ratio = " << num(s.timestep.contactOverlapRatio)
    << "\ncontact_impact_velocity = " << num(s.timestep.contactImpactVelocity)
    << "\ncontact_coordination = " << s.timestep.contactCoordination << "\n";
  if (t.mechanics) o << "mass_scaling = " << num(s.timestep.massScaling) << "\n";
  o << "\n[stop]\nmax_steps = " << c.stop.maxSteps << "\nbroken_bond_fraction = " << num(c.stop.brokenBondFraction)
    << "\nkinetic_energy_below = " << num(c.stop.kineticEnergyBelow)
    << "\nkinetic_energy_after = " << num(c.stop.kineticEnergyAfter)
    << "\nbiomass_fraction_below = " << num(c.stop.biomassFractionBelow) << "\n";
  const OutputSettings& out = c.output;
  o << "\n[output]\nhistory_every_steps = " << out.historyEverySteps
    << "\nhistory_every_time = " << num(out.historyEveryTime) << "\nsnapshot_every_steps = " << out.snapshotEverySteps
    << "\nsnapshot_every_time = " << num(out.snapshotEveryTime)
    << "\ncheckpoint_every_steps = " << out.checkpointEverySteps
    << "\ncheckpoint_every_wall_seconds = " << num(out.checkpointEveryWallSeconds)
    << "\nelastic_energy = " << boolText(out.elasticEnergy)
    << "\nsignificant_contact_force = " << num(out.significantContactForce)
    << "\nsnapshot_precision = " << quote(out.snapshotFloat ? "float" : "double")
    << "\nsnapshot_compression = " << out.snapshotCompression << "\n";
  if (out.snapshotFields) {
    o << "snapshot_fields = [";
    for (std::size_t k = 0; k < out.snapshotFields->size(); ++k) o << (k ? ", " : "") << quote((*out.snapshotFields)[k]);
    o << "]\n";
  }
  for (const ParticleMaterial& m : s.particleMaterials)
    o << "\n[[particle_material]]\nname = " << quote(m.name) << "\ndensity = " << num(m.density)
      << "\nyoungs_modulus = " << num(m.youngsModulus) << "\npoisson_ratio = " << num(m.poissonRatio) << "\n";
  for (const BondMaterial& m : s.bondMaterials)
    o << "\n[[bond_material]]\nname = " << quote(m.name) << "\nyoungs_modulus = " << num(m.youngsModulus)
      << "\npoisson_ratio = " << num(m.poissonRatio) << "\nnormal_strength = " << num(m.normalStrength)
      << "\nshear_strength = " << num(m.shearStrength) << "\n";
  o << "\n[contact]\nskin = " << num(s.contacts.skin) << "\n";
  law(o, "particle", s.particleContact);
  law(o, "wall", s.wallContact);
  const char* kinds[] = {"none", "viscous", "local"};
  o << "\n[damping]\nkind = \"" << kinds[static_cast<int>(s.damping.kind)] << "\"\ncoefficient = "
    << num(s.damping.coefficient) << "\n";
  o << "\n[blowup]\nmax_step_over_radius = " << num(s.blowup.maxStepOverRadius)
    << "\nenergy_ratio = " << num(s.blowup.energyRatio) << "\nenergy_warn_ratio = " << num(s.blowup.energyWarnRatio)
    << "\nenergy_check_every = " << s.blowup.energyCheckEvery
    << "\n";
  if (s.domain.bounded()) o << "\n[domain]\nlo = " << vec(s.domain.lo) << "\nhi = " << vec(s.domain.hi) << "\n";
  for (const WallSpec& w : s.walls)
    o << "\n[[wall]]\nname = " << quote(w.name) << "\npoint = " << vec(w.point) << "\nnormal = " << vec(w.normal)
      << "\nvelocity = " << vec(w.velocity) << "\nmaterial = " << w.material << "\n";
  if (c.structure.used) {
    o << "\n[structure]\nfile = " << quote(c.structure.file) << "\nsha256 = " << quote(c.structure.sha256)
      << "\nmaterial = " << c.structure.material << "\nbond_material = " << c.structure.bondMaterial
      << "\nbulk_density = " << num(c.structure.bulkDensity) << "\nslice_length = " << num(c.structure.sliceLength)
      << "\nrest_length = " << quote(c.structure.restLength)
      << "\nmin_fragment_fraction = " << num(c.structure.minFragmentFraction) << "\n";
    for (const InitialVelocity& v : c.initialVelocities) {
      o << "\n[[initial_velocity]]\n";
      if (v.lo) o << "lo = " << vec(*v.lo) << "\nhi = " << vec(*v.hi) << "\n";
      o << "velocity = " << vec(v.velocity) << "\nangular_velocity = " << vec(v.angularVelocity)
        << "\nprescribed = " << boolText(v.prescribed) << "\n";
    }
  } else {
    for (const ParticleSpec& p : s.particles) {
      o << "\n[[particle]]\nposition = " << vec(p.position) << "\nradius = " << num(p.radius)
        << "\nvelocity = " << vec(p.velocity) << "\nangular_velocity = " << vec(p.angularVelocity)
        << "\nmaterial = " << p.material << "\n";
      if (p.mass > 0) o << "mass = " << num(p.mass) << "\n";
      if (p.prescribed) o << "prescribed = true\n";
      if (!(p.externalArea < 0)) o << "external_area = " << num(p.externalArea) << "\n";
    }
    for (const BondSpec& b : s.bonds)
      o << "\n[[bond]]\nparticles = [" << b.i << ", " << b.j << "]\nradius = " << num(b.radius)
        << "\nrest_length = " << num(b.restLength) << "\nmaterial = " << b.material << "\n";
  }
  return o.str();
}

}  // namespace pbpm
