#include "solver/io/scene_toml.h"
#include "solver/io/scene_toml_reader.h"

#include <toml++/toml.h>

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include "analysis/fragments.h"
#include "common/error.h"
#include "common/memory.h"
#include "solver/params.h"
#include "solver/scene_builder.h"
#include "solver/state.h"
#include "solver/timestep_estimate.h"
#include "structure/structure.h"

namespace pbpm {
namespace {

using namespace scene_toml_detail;

// A material reference: its name or its 0-based index in the list.
template <class M>
std::uint16_t materialRef(Reader& r, const std::string& k, const std::vector<M>& list, const char* listKey) {
  const toml::node* n = r.get(k);
  if (!n) return 0;
  std::string names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (n->is_string() && *n->value<std::string>() == list[i].name) return static_cast<std::uint16_t>(i);
    names += (names.empty() ? "'" : ", '") + list[i].name + "'";
  }
  if (n->is_integer()) {
    const std::int64_t i = *n->value<std::int64_t>();
    if (i >= 0 && i < static_cast<std::int64_t>(list.size())) return static_cast<std::uint16_t>(i);
  }
  r.fail(k, *n, std::string("the name or index of a [[") + listKey + "] (" + (names.empty() ? "none defined" : names) + ")");
}

void readContactLaw(Reader& r, ContactLaw& law) {
  law.restitution = r.number("restitution", law.restitution, Range{0, 1, true, false});
  law.friction = r.number("friction", law.friction, kNonNegative);
  law.rollingFriction = r.number("rolling_friction", law.rollingFriction, kNonNegative);
  law.clampAttraction = r.boolean("clamp_attraction", law.clampAttraction);
  law.tangentialDamping = r.boolean("tangential_damping", law.tangentialDamping);
  r.finish({"restitution", "friction", "rolling_friction", "clamp_attraction", "tangential_damping"});
}

void readSwitches(Reader& top, RunConfig& c) {
  ThermalSettings& t = c.scene.thermal;
  if (const toml::table* tab = top.table("physics")) {
    Reader r(*tab, "physics", top.where());
    t.mechanics = r.boolean("mechanics", t.mechanics);
    t.thermal = r.boolean("thermal", t.thermal);
    t.chemistry = r.boolean("chemistry", t.chemistry);
    t.laws.drying.enabled = r.boolean("drying", t.laws.drying.enabled);
    if (r.has("drying") && !r.has("chemistry"))
      r.failText("drying", "drying is part of the chemistry: expected chemistry = true with it");
    t.shrinkage = r.boolean("shrinkage", t.shrinkage);
    if (!t.mechanics && !t.thermal) r.failText("mechanics", "mechanics and thermal are both off; expected at least one on");
    if (t.chemistry && !t.thermal) r.failText("chemistry", "chemistry needs thermal = true (the kinetics follow T)");
    if (t.shrinkage && !t.chemistry) r.failText("shrinkage", "shrinkage needs chemistry = true (it follows the mass loss)");
    c.scene.contacts.enabled = r.boolean("particle_contacts", c.scene.contacts.enabled);
    c.scene.gravity = r.vec3("gravity", c.scene.gravity);
    r.finish({"mechanics", "thermal", "chemistry", "drying", "shrinkage", "particle_contacts", "gravity"});
  }
}

void readTime(Reader& top, RunConfig& c) {
  const toml::table* t = top.table("time");
  if (!t) throw InputError(top.where() + ": [time] is missing; expected a table with dt (or dt_fraction_of_critical; "
                           "not for a scene without mechanics) and end_time or stop.max_steps");
  Reader r(*t, "time", top.where());
  TimestepSettings& ts = c.scene.timestep;
  const auto dt = r.optNumber("dt", kPositive);
  c.dtFractionOfCritical = r.optNumber("dt_fraction_of_critical", Range{0, 1, true, false});
  if (dt && c.dtFractionOfCritical) r.failText("dt", "give either dt or dt_fraction_of_critical, not both");
  if (!dt && !c.dtFractionOfCritical && c.scene.thermal.mechanics)
    r.failText("dt", "missing; expected dt (s) or dt_fraction_of_critical");
  if (dt) ts.dt = *dt;
  ts.allowAboveCritical = r.boolean("allow_above_critical", ts.allowAboveCritical);
  c.stop.endTime = r.number("end_time", 0.0, kNonNegative);
  c.scene.endTime = c.stop.endTime;
  ts.contactOverlapRatio = r.number("contact_overlap_ratio", ts.contactOverlapRatio, Range{0, 1, true, false});
  ts.contactImpactVelocity = r.number("contact_impact_velocity", ts.contactImpactVelocity, kNonNegative);
  ts.contactCoordination = static_cast<int>(r.count("contact_coordination", ts.contactCoordination, 1));
  ts.massScaling = r.number("mass_scaling", ts.massScaling, Range{1, kInf, false, false});
  if (!c.scene.thermal.mechanics)  // a transport-only scene has no mechanical step to set
    for (const char* k : {"dt", "dt_fraction_of_critical", "mass_scaling"})
      if (r.has(k)) r.failText(k, "physics.mechanics is false: the transport step is thermal.dt or "
                                  "thermal.dt_fraction_of_limit; expected no " + std::string(k) + " in [time]");
  r.finish({"dt", "dt_fraction_of_critical", "allow_above_critical", "end_time", "contact_overlap_ratio",
            "contact_impact_velocity", "contact_coordination", "mass_scaling"});
}

void readMaterials(Reader& top, RunConfig& c) {
  auto pm = top.tables("particle_material");
  if (!pm.empty()) c.scene.particleMaterials.clear();
  for (std::size_t i = 0; i < pm.size(); ++i) {
    Reader r(*pm[i], indexed("particle_material", i), top.where());
    ParticleMaterial m;
    m.name = r.string("name", "particle" + std::to_string(i));
    m.density = r.number("density", m.density, kPositive);
    m.youngsModulus = r.number("youngs_modulus", m.youngsModulus, kPositive);
    m.poissonRatio = r.number("poisson_ratio", m.poissonRatio, Range{-1, 0.5, true, false});
    r.finish({"name", "density", "youngs_modulus", "poisson_ratio"});
    c.scene.particleMaterials.push_back(m);
  }
  auto bm = top.tables("bond_material");
  if (!bm.empty()) c.scene.bondMaterials.clear();
  for (std::size_t i = 0; i < bm.size(); ++i) {
    Reader r(*bm[i], indexed("bond_material", i), top.where());
    BondMaterial m;
    m.name = r.string("name", "bond" + std::to_string(i));
    m.youngsModulus = r.number("youngs_modulus", m.youngsModulus, kPositive);
    m.poissonRatio = r.number("poisson_ratio", m.poissonRatio, Range{-1, 0.5, true, false});
    m.normalStrength = r.number("normal_strength", m.normalStrength, kPositive);
    m.shearStrength = r.number("shear_strength", m.shearStrength, kPositive);
    r.finish({"name", "youngs_modulus", "poisson_ratio", "normal_strength", "shear_strength"});
    c.scene.bondMaterials.push_back(m);
  }
  if (c.scene.particleMaterials.size() > 1000 || c.scene.bondMaterials.size() > 1000)
    throw InputError(top.where() + ": too many materials; expected at most 1000 of each kind");
}

void readContacts(Reader& top, RunConfig& c) {
  if (const toml::table* t = top.table("contact")) {
    Reader r(*t, "contact", top.where());
    c.scene.contacts.skin = r.number("skin", c.scene.contacts.skin, kNonNegative);
    if (const toml::table* p = r.table("particle")) {
      Reader q(*p, "contact.particle", top.where());
      readContactLaw(q, c.scene.particleContact);
    }
    if (const toml::table* w = r.table("wall")) {
      Reader q(*w, "contact.wall", top.where());
      readContactLaw(q, c.scene.wallContact);
    }
    r.finish({"skin", "particle", "wall"});
  }
  if (const toml::table* t = top.table("damping")) {
    Reader r(*t, "damping", top.where());
    const std::string kind = r.string("kind", "none");
    if (kind == "none") c.scene.damping.kind = DampingKind::None;
    else if (kind == "viscous") c.scene.damping.kind = DampingKind::Viscous;
    else if (kind == "local") c.scene.damping.kind = DampingKind::Local;
    else r.fail("kind", *r.get("kind"), "'none', 'viscous' (c in 1/s) or 'local' (alpha in [0, 1))");
    const Range range = c.scene.damping.kind == DampingKind::Local ? Range{0, 1, false, true} : kNonNegative;
    c.scene.damping.coefficient = r.number("coefficient", 0.0, range);
    r.finish({"kind", "coefficient"});
  }
  if (const toml::table* t = top.table("blowup")) {
    Reader r(*t, "blowup", top.where());
    BlowupSettings& b = c.scene.blowup;
    b.maxStepOverRadius = r.number("max_step_over_radius", b.maxStepOverRadius, kPositive);
    b.energyRatio = r.number("energy_ratio", b.energyRatio, Range{1, kInf, true, false});
    b.energyWarnRatio = r.number("energy_warn_ratio", b.energyWarnRatio, Range{1, kInf, true, false});
    b.energyCheckEvery = static_cast<int>(r.count("energy_check_every", b.energyCheckEvery, 1));
    r.finish({"max_step_over_radius", "energy_ratio", "energy_warn_ratio", "energy_check_every"});
  }
  if (const toml::table* t = top.table("domain")) {
    Reader r(*t, "domain", top.where());
    const auto lo = r.optVec3("lo"), hi = r.optVec3("hi");
    if (!lo || !hi) r.failText(lo ? "hi" : "lo", "missing; a domain needs lo and hi (m)");
    if (!(lo->x < hi->x && lo->y < hi->y && lo->z < hi->z)) r.failText("hi", "expected hi > lo in every axis");
    c.scene.domain.lo = *lo;
    c.scene.domain.hi = *hi;
    r.finish({"lo", "hi"});
  }
}

void readWalls(Reader& top, RunConfig& c) {
  auto ws = top.tables("wall");
  if (ws.size() > static_cast<std::size_t>(kMaxWalls))
    throw InputError(top.where() + ": [[wall]] has " + std::to_string(ws.size()) + " entries; expected at most " +
                     std::to_string(kMaxWalls));
  for (std::size_t i = 0; i < ws.size(); ++i) {
    Reader r(*ws[i], indexed("wall", i), top.where());
    WallSpec w;
    w.name = r.string("name", "wall" + std::to_string(i));
    const auto point = r.optVec3("point"), normal = r.optVec3("normal", true);
    if (!point) r.failText("point", "missing; expected a point of the plane [x, y, z] (m)");
    if (!normal) r.failText("normal", "missing; expected the plane's normal into the domain [x, y, z]");
    w.point = *point;
    w.normal = *normal;
    w.velocity = r.vec3("velocity", {});
    w.material = materialRef(r, "material", c.scene.particleMaterials, "particle_material");
    if (r.boolean("touch", false)) c.touchingWalls.push_back(i);
    r.finish({"name", "point", "normal", "velocity", "material", "touch"});
    c.scene.walls.push_back(w);
  }
}

void readParticles(Reader& top, RunConfig& c) {
  Scene& s = c.scene;
  auto ps = top.tables("particle");
  for (std::size_t i = 0; i < ps.size(); ++i) {
    Reader r(*ps[i], indexed("particle", i), top.where());
    ParticleSpec p;
    const auto x = r.optVec3("position");
    if (!x) r.failText("position", "missing; expected [x, y, z] (m)");
    p.position = *x;
    const auto radius = r.optNumber("radius", kPositive);
    if (!radius) r.failText("radius", "missing; expected a radius > 0 (m)");
    p.radius = *radius;
    p.velocity = r.vec3("velocity", {});
    p.angularVelocity = r.vec3("angular_velocity", {});
    p.material = materialRef(r, "material", s.particleMaterials, "particle_material");
    p.mass = r.number("mass", 0.0, kNonNegative);
    p.prescribed = r.boolean("prescribed", false);
    p.externalArea = r.number("external_area", -1.0, kNonNegative);
    r.finish({"position", "radius", "velocity", "angular_velocity", "material", "mass", "prescribed", "external_area"});
    s.particles.push_back(p);
  }
  auto blocks = top.tables("block");
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    Reader r(*blocks[i], indexed("block", i), top.where());
    BlockSpec b;
    if (const toml::node* n = r.get("size")) {
      const toml::array* a = n->as_array();
      bool ok = a && a->size() == 3;
      int v[3] = {0, 0, 0};
      for (int k = 0; ok && k < 3; ++k) {
        const auto e = a->get(k)->value<std::int64_t>();
        ok = a->get(k)->is_integer() && *e >= 1 && *e <= 1000;
        if (ok) v[k] = static_cast<int>(*e);
      }
      if (!ok) r.fail("size", *n, "[nx, ny, nz], integers in [1, 1000]");
      b.nx = v[0], b.ny = v[1], b.nz = v[2];
      // ~1 kB per particle with its bonds, contacts and the solver's arrays: refused before the
      // particles are made when the machine cannot hold them
      const double count = double(b.nx) * b.ny * b.nz;
      if (!fitsInMemory(1024.0 * count))
        r.failText("size", std::to_string(std::llround(count)) + " particles need ~" +
                               std::to_string(std::llround(count * 1024 / 1e9)) + " GB (about 1 kB each); this machine has " +
                               std::to_string(std::llround(double(physicalMemoryBytes()) / 1e9)) +
                               " GB: expected a block that fits in 75 % of it");
    } else {
      r.failText("size", "missing; expected [nx, ny, nz] particles per edge");
    }
    b.radius = r.number("radius", b.radius, kPositive);
    b.spacing = r.number("spacing", b.spacing, kPositive);
    b.jitter = r.number("jitter", b.jitter, kNonNegative);
    b.bondReach = r.number("bond_reach", b.bondReach, kNonNegative);
    b.bondRadius = r.number("bond_radius", b.bondRadius, kPositive);
    b.origin = r.vec3("origin", b.origin);
    b.velocity = r.vec3("velocity", b.velocity);
    b.randomVelocity = r.number("random_velocity", b.randomVelocity, kNonNegative);
    b.seed = r.count("seed", b.seed);
    b.material = materialRef(r, "material", s.particleMaterials, "particle_material");
    b.bondMaterial = materialRef(r, "bond_material", s.bondMaterials, "bond_material");
    r.finish({"size", "radius", "spacing", "jitter", "bond_reach", "bond_radius", "origin", "velocity",
              "random_velocity", "seed", "material", "bond_material"});
    addBondedBlock(s, b);
  }
  auto bs = top.tables("bond");
  for (std::size_t i = 0; i < bs.size(); ++i) {
    Reader r(*bs[i], indexed("bond", i), top.where());
    BondSpec b;
    const toml::node* n = r.get("particles");
    const std::string expected =
        "[i, j], two different particle indices (0-based) < " + std::to_string(s.particles.size());
    if (!n) r.failText("particles", "missing; expected " + expected);
    const toml::array* a = n->as_array();
    bool ok = a && a->size() == 2 && a->get(0)->is_integer() && a->get(1)->is_integer();
    std::int64_t ij[2] = {-1, -1};
    if (ok) ij[0] = *a->get(0)->value<std::int64_t>(), ij[1] = *a->get(1)->value<std::int64_t>();
    const auto n64 = static_cast<std::int64_t>(s.particles.size());
    ok = ok && ij[0] >= 0 && ij[1] >= 0 && ij[0] < n64 && ij[1] < n64 && ij[0] != ij[1];
    if (!ok) r.fail("particles", *n, expected);
    b.i = static_cast<std::uint32_t>(ij[0]);
    b.j = static_cast<std::uint32_t>(ij[1]);
    const auto radius = r.optNumber("radius", kPositive);
    if (!radius) r.failText("radius", "missing; expected the bond radius R_b > 0 (m)");
    b.radius = *radius;
    b.restLength = r.number("rest_length", 0.0, kNonNegative);
    b.material = materialRef(r, "material", s.bondMaterials, "bond_material");
    r.finish({"particles", "radius", "rest_length", "material"});
    s.bonds.push_back(b);
  }
  if (const toml::table* t = top.table("structure")) {
    Reader r(*t, "structure", top.where());
    c.structure.used = true;
    c.structure.file = r.string("file", "");
    c.structure.sha256 = r.string("sha256", "");
    c.structure.material = materialRef(r, "material", s.particleMaterials, "particle_material");
    c.structure.bondMaterial = materialRef(r, "bond_material", s.bondMaterials, "bond_material");
    c.structure.bulkDensity = r.number("bulk_density", 0.0, kNonNegative);
    c.structure.sliceLength = r.number("slice_length", 0.0, kNonNegative);
    c.structure.restLength = r.string("rest_length", "structure");
    c.structure.minFragmentFraction = r.number("min_fragment_fraction", 0.0, Range{0, 1, false, false});
    if (c.structure.restLength != "structure" && c.structure.restLength != "distance")
      r.fail("rest_length", *r.get("rest_length"), "'structure' (the file's rest lengths) or 'distance' (force-free start)");
    r.finish({"file", "sha256", "material", "bond_material", "bulk_density", "slice_length", "rest_length",
              "min_fragment_fraction"});
    if (!s.particles.empty())
      r.failText("file", "a scene takes its particles from [[particle]]/[[block]] or from a structure, not both");
  }
  auto ivs = top.tables("initial_velocity");
  for (std::size_t i = 0; i < ivs.size(); ++i) {
    Reader r(*ivs[i], indexed("initial_velocity", i), top.where());
    InitialVelocity v;
    v.lo = r.optVec3("lo");
    v.hi = r.optVec3("hi");
    if (v.lo.has_value() != v.hi.has_value()) r.failText(v.lo ? "hi" : "lo", "missing; a box needs lo and hi (m)");
    v.velocity = r.vec3("velocity", {});
    v.angularVelocity = r.vec3("angular_velocity", {});
    v.prescribed = r.boolean("prescribed", false);
    r.finish({"lo", "hi", "velocity", "angular_velocity", "prescribed"});
    c.initialVelocities.push_back(v);
  }
}

void readOutput(Reader& top, RunConfig& c) {
  if (const toml::table* t = top.table("output")) {
    Reader r(*t, "output", top.where());
    OutputSettings& o = c.output;
    o.historyEverySteps = r.count("history_every_steps", 0, 0);
    o.historyEveryTime = r.number("history_every_time", 0.0, kNonNegative);
    o.snapshotEverySteps = r.count("snapshot_every_steps", 0, 0);
    o.snapshotEveryTime = r.number("snapshot_every_time", 0.0, kNonNegative);
    o.checkpointEverySteps = r.count("checkpoint_every_steps", 0, 0);
    o.checkpointEveryWallSeconds = r.number("checkpoint_every_wall_seconds", o.checkpointEveryWallSeconds, kNonNegative);
    o.elasticEnergy = r.boolean("elastic_energy", o.elasticEnergy);
    o.significantContactForce = r.number("significant_contact_force", 0.0, kNonNegative);
    o.snapshotFields = r.optStrings("snapshot_fields");
    const std::string precision = r.string("snapshot_precision", "double");
    if (precision != "double" && precision != "float")
      r.failText("snapshot_precision", "'" + precision + "'; expected \"double\" or \"float\"");
    o.snapshotFloat = precision == "float";
    const std::uint64_t level = r.count("snapshot_compression", 0, 0);
    if (level > 9) r.failText("snapshot_compression", std::to_string(level) + "; expected a deflate level 0-9 (0: off)");
    o.snapshotCompression = int(level);
    r.finish({"history_every_steps", "history_every_time", "snapshot_every_steps", "snapshot_every_time",
              "checkpoint_every_steps", "checkpoint_every_wall_seconds", "elastic_energy", "significant_contact_force",
              "snapshot_fields", "snapshot_precision", "snapshot_compression"});
  }
  if (const toml::table* t = top.table("stop")) {
    Reader r(*t, "stop", top.where());
    StopCriteria& s = c.stop;
    s.maxSteps = r.count("max_steps", 0, 0);
    s.brokenBondFraction = r.number("broken_bond_fraction", 0.0, Range{0, 1, false, false});
    s.kineticEnergyBelow = r.number("kinetic_energy_below", 0.0, kNonNegative);
    s.kineticEnergyAfter = r.number("kinetic_energy_after", 0.0, kNonNegative);
    s.biomassFractionBelow = r.number("biomass_fraction_below", 0.0, Range{0, 1, false, true});
    if (s.biomassFractionBelow > 0 && !c.scene.thermal.chemistry)
      r.failText("biomass_fraction_below", "needs physics.chemistry = true");
    r.finish({"max_steps", "broken_bond_fraction", "kinetic_energy_below", "kinetic_energy_after",
              "biomass_fraction_below"});
  }
  if (!(c.stop.endTime > 0) && c.stop.maxSteps == 0)
    throw InputError(top.where() + ": the run has no end; expected time.end_time > 0 or stop.max_steps > 0");
}

void applyInitialVelocities(RunConfig& c, std::size_t first) {
  for (const InitialVelocity& v : c.initialVelocities)
    for (std::size_t k = first; k < c.scene.particles.size(); ++k) {
      ParticleSpec& p = c.scene.particles[k];
      const Vec3d& x = p.position;
      if (v.lo && !(x.x >= v.lo->x && x.y >= v.lo->y && x.z >= v.lo->z && x.x <= v.hi->x && x.y <= v.hi->y &&
                    x.z <= v.hi->z))
        continue;
      p.velocity = v.velocity;
      p.angularVelocity = v.angularVelocity;
      p.prescribed = p.prescribed || v.prescribed;
    }
}

RunConfig parseTable(const toml::table& root, const std::string& where) {
  RunConfig c;
  c.sceneFile = where;
  // A scene starts from an empty particle list and the paper's materials (Scene's defaults).
  Reader top(root, "", where);
  if (const toml::node* n = top.get("format_version"); n && !(n->is_integer() && *n->value<std::int64_t>() == kSceneFormatVersion))
    top.fail("format_version", *n, std::to_string(kSceneFormatVersion));
  c.title = top.string("title", "");
  readSwitches(top, c);
  readTime(top, c);
  readMaterials(top, c);
  readContacts(top, c);
  readWalls(top, c);
  readParticles(top, c);
  readConversion(top, c);
  readOutput(top, c);
  top.finish({"format_version", "title", "physics", "time", "particle_material", "bond_material", "contact",
              "damping", "blowup", "domain", "wall", "particle", "block", "bond", "structure", "initial_velocity",
              "thermal", "chemistry", "shrinkage", "output", "stop"});
  if (!c.structure.used) applyInitialVelocities(c, 0);
  return c;
}

}  // namespace

RunConfig parseSceneText(const std::string& text, const std::string& where) {
  toml::table root;
  try {
    root = toml::parse(text, where);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw InputError(where + ": not a valid TOML file: " + std::string(e.description()) + " (line " +
                     std::to_string(src.begin.line) + ", column " + std::to_string(src.begin.column) + ")");
  }
  return parseTable(root, where);
}

RunConfig parseSceneFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError("scene file '" + path + "' does not exist or is not a file (--scene)");
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  if (!in && !in.eof()) throw InputError("scene file '" + path + "' cannot be read");
  return parseSceneText(ss.str(), path);
}

void applyStructure(RunConfig& c, const Structure& full, const std::string& sha256, const std::vector<double>& mass) {
  const std::string where = c.sceneFile + ": structure '" + c.structure.file + "'";
  if (!c.structure.sha256.empty() && c.structure.sha256 != sha256)
    throw InputError(where + " has SHA-256 " + sha256 + "; expected structure.sha256 = " + c.structure.sha256 +
                     " (the scene names another file's contents)");
  c.structure.sha256 = sha256;
  if (!mass.empty() && mass.size() != full.particleCount())
    throw std::logic_error("applyStructure: one mass per structure particle expected");
  // The slice: particles within slice_length / 2 of the mean z, the bonds between them.
  std::vector<std::size_t> keep;
  {
    double zc = 0;
    for (std::size_t k = 0; k < full.particleCount(); ++k) zc += full.position[3 * k + 2];
    zc /= double(std::max<std::size_t>(1, full.particleCount()));
    for (std::size_t k = 0; k < full.particleCount(); ++k)
      if (!(c.structure.sliceLength > 0) || std::fabs(full.position[3 * k + 2] - zc) <= 0.5 * c.structure.sliceLength)
        keep.push_back(k);
    if (keep.empty())
      throw InputError(where + ": no particle within structure.slice_length = " + std::to_string(c.structure.sliceLength) +
                       " m of its mean z; expected a slice length of at least a particle diameter");
  }
  std::vector<std::int64_t> renumber(full.particleCount(), -1);
  for (std::size_t k = 0; k < keep.size(); ++k) renumber[keep[k]] = std::int64_t(k);
  if (c.structure.minFragmentFraction > 0) {  // the fragments of the slice's own bonds
    struct Pair {
      std::uint32_t i, j;
    };
    std::vector<Pair> pairs;
    for (std::size_t b = 0; b < full.bondCount(); ++b) {
      const std::int64_t i = renumber[full.pair[2 * b]], j = renumber[full.pair[2 * b + 1]];
      if (i >= 0 && j >= 0) pairs.push_back({std::uint32_t(i), std::uint32_t(j)});
    }
    const Fragments fr = findFragments(
        keep.size(), pairs, [](std::size_t) { return true; }, [](std::size_t) { return true; });
    std::vector<std::size_t> kept;
    for (std::size_t k = 0; k < keep.size(); ++k)
      if (double(fr.size[fr.id[k]]) >= c.structure.minFragmentFraction * double(keep.size())) kept.push_back(keep[k]);
    if (kept.empty())
      throw InputError(where + ": no fragment holds structure.min_fragment_fraction = " +
                       std::to_string(c.structure.minFragmentFraction) + " of the particles; expected a smaller fraction");
    keep = std::move(kept);
    std::fill(renumber.begin(), renumber.end(), -1);
    for (std::size_t k = 0; k < keep.size(); ++k) renumber[keep[k]] = std::int64_t(k);
  }
  const std::size_t first = c.scene.particles.size();
  for (const std::size_t k : keep) {
    ParticleSpec p;
    p.position = {full.position[3 * k], full.position[3 * k + 1], full.position[3 * k + 2]};
    p.radius = full.radius[k];
    p.material = c.structure.material;
    if (!mass.empty()) p.mass = mass[k];
    if (!full.externalArea.empty()) p.externalArea = full.externalArea[k];
    c.scene.particles.push_back(p);
  }
  if (c.structure.bulkDensity > 0) {
    const auto it = full.attributes.find("result.hull_volume");
    double hull = 0;
    if (it != full.attributes.end()) hull = std::strtod(it->second.c_str(), nullptr);
    if (!(hull > 0) || !std::isfinite(hull))
      throw InputError(where + " has no attribute result.hull_volume (m^3; written by ct2bpm build since session 8); "
                       "structure.bulk_density needs it: remove bulk_density or rebuild the structure");
    // rho_p from the whole structure (its hull and all its particles); a slice keeps that density.
    double volume = 0;
    for (double r : full.radius) volume += 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
    const double rho = c.structure.bulkDensity * hull / volume;
    for (std::size_t k = first; k < c.scene.particles.size(); ++k) {
      const double r = c.scene.particles[k].radius;
      c.scene.particles[k].mass = rho * 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
    }
  }
  for (std::size_t k = 0; k < full.bondCount(); ++k) {
    const std::int64_t i = renumber[full.pair[2 * k]], j = renumber[full.pair[2 * k + 1]];
    if (i < 0 || j < 0) continue;
    BondSpec b;
    b.i = static_cast<std::uint32_t>(first + i);
    b.j = static_cast<std::uint32_t>(first + j);
    b.radius = full.bondRadius[k];
    b.restLength = c.structure.restLength == "distance" ? 0.0 : full.bondLength0[k];  // 0: the centre distance
    b.material = c.structure.bondMaterial;
    c.scene.bonds.push_back(b);
  }
  applyInitialVelocities(c, first);
}

void resolveScene(RunConfig& c) {
  if (c.scene.particles.empty())
    throw InputError(c.sceneFile + ": the scene has no particles; expected [[particle]], [[block]] or a structure "
                     "([structure] or --structure)");
  // wall.touch: the plane moved along its normal until the nearest particle just touches it (a
  // platen set onto a pellet whose size the scene does not know, e.g. after shrinkage). Written
  // out moved (and without touch) by resolvedSceneToml, so a restart places it the same.
  for (const std::size_t w : c.touchingWalls) {
    WallSpec& wall = c.scene.walls[w];
    const double len = norm(wall.normal);
    if (!(len > 0) || !std::isfinite(len)) continue;  // validateScene names the bad normal
    const Vec3d n = wall.normal / len;
    double gap = std::numeric_limits<double>::infinity();
    for (const ParticleSpec& p : c.scene.particles) gap = std::min(gap, dot(p.position - wall.point, n) - p.radius);
    wall.point = wall.point + n * gap;
  }
  c.touchingWalls.clear();
  if (c.dtFractionOfCritical) {
    const State<double> st = makeState<double>(c.scene);
    const TimestepEstimate e = estimateTimestep(st, makeModelTables<double>(c.scene), c.scene);
    if (!std::isfinite(e.critical))
      throw InputError(c.sceneFile + ": time.dt_fraction_of_critical is set but the scene has no bond or contact "
                       "to estimate a critical step from; expected time.dt");
    c.scene.timestep.dt = *c.dtFractionOfCritical * e.critical;
    c.dtFractionOfCritical.reset();
  }
  try {
    validateScene(c.scene);
  } catch (const InputError& e) {
    std::string m = e.what();
    if (m.rfind("scene: ", 0) == 0) m = m.substr(7);
    // validateScene names Scene's C++ fields; say them as the file's keys.
    for (const auto& [from, to] :
         {std::pair{"particleMaterials[", "particle_material["}, {"bondMaterials[", "bond_material["},
          {"walls[", "wall["}, {"particles[", "particle["}, {"bonds[", "bond["}, {"youngsModulus", "youngs_modulus"},
          {"poissonRatio", "poisson_ratio"}, {"normalStrength", "normal_strength"}, {"shearStrength", "shear_strength"},
          {"angularVelocity", "angular_velocity"}, {"restLength", "rest_length"}, {"timestep.", "time."},
          {"endTime", "time.end_time"}, {"contacts.skin", "contact.skin"}})
      for (std::size_t at = m.find(from); at != std::string::npos; at = m.find(from, at + std::strlen(to)))
        m.replace(at, std::strlen(from), to);
    throw InputError(c.sceneFile + ": " + m + " (validated scene; keys in docs/scene.md)");
  }
}

}  // namespace pbpm
