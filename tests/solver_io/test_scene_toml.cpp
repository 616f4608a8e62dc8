// The scene-file parser: fields land where they belong, the resolved scene reads back to the same
// scene, and every bad value is an InputError naming the file, the key path and what was expected.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/error.h"
#include "solver/io/scene_toml.h"

namespace pbpm {
namespace {

const std::string kBase = R"(
[time]
dt = 1e-8
end_time = 1e-6
[[particle_material]]
name = "pellet"
density = 1200.0
youngs_modulus = 160e6
[[bond_material]]
name = "b"
[[particle]]
position = [0.0, 0.0, 0.0]
radius = 130e-6
[[particle]]
position = [260e-6, 0.0, 0.0]
radius = 130e-6
velocity = [1.0, 0, 0]
material = "pellet"
[[bond]]
particles = [0, 1]
radius = 50e-6
)";

// The InputError message of parsing `text`, "" if it parses.
std::string error(const std::string& text) {
  try {
    RunConfig c = parseSceneText(text, "s.toml");
    resolveScene(c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SceneToml, FieldsLandInTheScene) {
  RunConfig c = parseSceneText(kBase + R"(
[physics]
gravity = [0, 0, -9.81]
particle_contacts = false
[contact.wall]
restitution = 0.7
[damping]
kind = "viscous"
coefficient = 3.0
[[wall]]
name = "floor"
point = [0, 0, -1e-3]
normal = [0, 0, 2]
velocity = [0, 0, 0.1]
[output]
history_every_time = 1e-7
snapshot_every_steps = 10
[stop]
max_steps = 50
broken_bond_fraction = 0.5
)", "s.toml");
  resolveScene(c);
  const Scene& s = c.scene;
  EXPECT_EQ(s.timestep.dt, 1e-8);
  EXPECT_EQ(c.stop.endTime, 1e-6);
  EXPECT_EQ(s.endTime, 1e-6);
  ASSERT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.particles[1].velocity.x, 1.0);
  EXPECT_EQ(s.particles[1].position.x, 260e-6);
  ASSERT_EQ(s.bonds.size(), 1u);
  EXPECT_EQ(s.bonds[0].radius, 50e-6);
  EXPECT_EQ(s.bonds[0].j, 1u);
  EXPECT_EQ(s.gravity.z, -9.81);
  EXPECT_FALSE(s.contacts.enabled);
  EXPECT_EQ(s.wallContact.restitution, 0.7);
  EXPECT_EQ(s.particleContact.restitution, 0.5);  // default
  EXPECT_EQ(s.damping.kind, DampingKind::Viscous);
  ASSERT_EQ(s.walls.size(), 1u);
  EXPECT_EQ(s.walls[0].normal.z, 2.0);
  EXPECT_EQ(s.walls[0].velocity.z, 0.1);
  EXPECT_EQ(c.output.historyEveryTime, 1e-7);
  EXPECT_EQ(c.output.snapshotEverySteps, 10u);
  EXPECT_EQ(c.stop.maxSteps, 50u);
  EXPECT_EQ(c.stop.brokenBondFraction, 0.5);
  EXPECT_EQ(s.bondMaterials[0].normalStrength, 30e6);  // paper default
}

TEST(SceneToml, ResolvedRoundTrip) {
  RunConfig a = parseSceneText(kBase + R"(
[[block]]
size = [2, 2, 1]
origin = [0, 1e-3, 0]
radius = 100e-6
spacing = 0.1234567890123e-3
random_velocity = 0.3
seed = 5
)", "s.toml");
  resolveScene(a);
  const std::string text = resolvedSceneToml(a);
  RunConfig b = parseSceneText(text, "resolved");
  resolveScene(b);
  EXPECT_EQ(resolvedSceneToml(b), text);
  ASSERT_EQ(b.scene.particles.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    EXPECT_EQ(a.scene.particles[k].position, b.scene.particles[k].position);
    EXPECT_EQ(a.scene.particles[k].velocity, b.scene.particles[k].velocity);
  }
  EXPECT_EQ(a.scene.bonds.size(), b.scene.bonds.size());
  EXPECT_EQ(a.scene.timestep.dt, b.scene.timestep.dt);
}

TEST(SceneToml, DtFractionOfCriticalIsResolved) {
  std::string text = kBase;
  text.replace(text.find("dt = 1e-8"), 9, "dt_fraction_of_critical = 0.1");
  RunConfig c = parseSceneText(text, "s.toml");
  resolveScene(c);
  EXPECT_GT(c.scene.timestep.dt, 1e-9);
  EXPECT_LT(c.scene.timestep.dt, 1e-6);
  EXPECT_NE(resolvedSceneToml(c).find("\ndt = "), std::string::npos);
}

struct BadCase {
  const char* what;
  std::string text;
  std::vector<std::string> mentions;  // the message must contain each
};

TEST(SceneToml, BadInputNamesFileKeyAndExpectation) {
  const auto with = [](const std::string& from, const std::string& to) {
    std::string t = kBase;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  const std::vector<BadCase> cases = {
      {"unknown key", with("density = 1200.0", "densty = 1200.0"), {"s.toml", "particle_material[0].densty", "density"}},
      {"unknown table", kBase + "[outptu]\n", {"s.toml", "'outptu'"}},
      {"NaN E", with("youngs_modulus = 160e6", "youngs_modulus = nan"),
       {"s.toml", "particle_material[0].youngs_modulus", "nan", "finite number > 0"}},
      {"negative radius", with("radius = 130e-6\n[[particle]]", "radius = -130e-6\n[[particle]]"),
       {"s.toml", "particle[0].radius", "-0.00013", "> 0"}},
      {"string for number", with("dt = 1e-8", "dt = \"fast\""), {"time.dt", "'fast'", "finite number"}},
      {"no dt", with("dt = 1e-8", ""), {"time.dt", "missing"}},
      {"no end", with("end_time = 1e-6", ""), {"end_time", "max_steps"}},
      {"bad vector", with("position = [0.0, 0.0, 0.0]", "position = [0.0, 0.0]"), {"particle[0].position", "3 finite"}},
      {"bad material", with("material = \"pellet\"", "material = \"wood\""), {"particle[1].material", "'pellet'"}},
      {"bond index", with("particles = [0, 1]", "particles = [0, 7]"), {"bond[0].particles", "< 2"}},
      {"restitution", kBase + "[contact.particle]\nrestitution = 0\n", {"contact.particle.restitution", "(0, 1]"}},
      {"thermal without table", kBase + "[physics]\nthermal = true\n", {"s.toml", "[thermal] is missing", "bed_temperature"}},
      {"chemistry without thermal", kBase + "[physics]\nchemistry = true\n", {"physics.chemistry", "thermal = true"}},
      {"moisture", kBase + "[physics]\nthermal = true\n[thermal]\ndt = 0.01\nbed_temperature = 1173\nmoisture_fraction = 1.0\n",
       {"thermal.moisture_fraction", "[0, 1)"}},
      {"NaN convection", kBase + "[physics]\nthermal = true\n[thermal]\ndt = 0.01\nbed_temperature = 1173\nconvection = nan\n",
       {"thermal.convection", "nan", ">= 0"}},
      {"negative bed", kBase + "[physics]\nthermal = true\n[thermal]\ndt = 0.01\nbed_temperature = -5\n",
       {"thermal.bed_temperature", "> 0"}},
      {"unknown law", kBase + "[physics]\nthermal = true\n[thermal]\ndt = 0.01\nbed_temperature = 1173\nheat_capacity = \"gronli\"\n",
       {"thermal.heat_capacity", "'gronli'", "table1"}},
      {"unknown area", kBase + "[physics]\nthermal = true\n[thermal]\ndt = 0.01\nbed_temperature = 1173\nexternal_area = \"voxels\"\n",
       {"thermal.external_area", "sphere"}},
      {"unknown thermal key", kBase + "[physics]\nthermal = true\n[thermal]\ndt = 0.01\nbed_temperature = 1173\nh = 550\n",
       {"thermal.h", "convection"}},
      {"mechanical dt without mechanics",
       "format_version = 1\n[physics]\nmechanics = false\nthermal = true\n[time]\ndt = 1e-7\nend_time = 1.0\n"
       "[[particle]]\nposition = [0.0, 0.0, 0.0]\nradius = 1e-4\n[thermal]\ndt = 0.01\nbed_temperature = 1173\n",
       {"time.dt", "physics.mechanics is false", "thermal.dt"}},
      {"chemistry table off", kBase + "[chemistry]\ndrying_heat = 1\n", {"[chemistry]", "physics.chemistry is false"}},
      {"syntax", kBase + "[time\n", {"s.toml", "TOML", "line"}},
      {"wall behind", kBase + "[[wall]]\npoint = [0, 0, 1]\nnormal = [0, 0, 1]\n", {"s.toml", "wall[0].point", "behind"}},
      {"zero normal", kBase + "[[wall]]\npoint = [0, 0, -1]\nnormal = [0, 0, 0]\n", {"wall[0].normal", "not all 0"}},
      {"line number", with("density = 1200.0", "density = -1"), {"line 7"}},
      {"fraction and dt", with("dt = 1e-8", "dt = 1e-8\ndt_fraction_of_critical = 0.5"), {"either dt"}},
      {"structure and particles", kBase + "[structure]\nfile = \"x.h5\"\n", {"not both"}},
  };
  for (const BadCase& c : cases) {
    const std::string m = error(c.text);
    ASSERT_FALSE(m.empty()) << c.what << ": parsed without error";
    for (const std::string& w : c.mentions) EXPECT_NE(m.find(w), std::string::npos) << c.what << ": '" << m << "' lacks '" << w << "'";
  }
}

TEST(SceneToml, MissingFile) {
  try {
    parseSceneFile("/nonexistent/scene.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.toml"), std::string::npos);
  }
}

}  // namespace
}  // namespace pbpm

namespace pbpm {
namespace {

// Every scene shipped in data/scenes parses (the documented example included).
TEST(SceneToml, ShippedScenesParse) {
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(PBPM_SOURCE_DIR) + "/data/scenes")) {
    if (e.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(parseSceneFile(e.path().string())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 11);
}

}  // namespace
}  // namespace pbpm
