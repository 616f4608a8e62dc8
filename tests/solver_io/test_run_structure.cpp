// A run whose particles and bonds come from a structure.h5 (the ct2bpm -> bpm-run hand-over):
// scene materials applied, bond rest length = length0, initial velocities by box, the structure's
// SHA-256 recorded in the resolved scene and checked on restart.
#include <gtest/gtest.h>


#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "results_read.h"
#include "scratch_dir.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"
#include "structure/structure_io.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

fs::path dir() {
  static const fs::path d = test::scratchDir("pbpm_run_structure_");
  return d;
}

// 3 x 2 x 1 particles, R = 100 um, spacing 210 um, bonds along x and y; length0 of the first bond is
// 1 % shorter than the distance (a pre-stressed bond: the rest length must come from the file).
Structure smallStructure() {
  Structure s;
  const double a = 210e-6;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i) {
      s.position.insert(s.position.end(), {i * a, j * a, 0.0});
      s.radius.push_back(100e-6);
    }
  const auto bond = [&](int p, int q) {
    s.pair.insert(s.pair.end(), {p, q});
    s.bondRadius.push_back(30e-6);
    s.bondLength0.push_back(a);
  };
  bond(0, 1), bond(1, 2), bond(3, 4), bond(4, 5), bond(0, 3), bond(1, 4), bond(2, 5);
  s.bondLength0[0] = 0.99 * a;
  s.voxelSize = 10e-6;
  s.attributes["seed"] = "1";
  return s;
}

const char* kScene = R"(
[time]
dt_fraction_of_critical = 0.2
[stop]
max_steps = 200
[[particle_material]]
name = "wood"
density = 1000.0
[[particle_material]]
name = "char"
density = 500.0
[[bond_material]]
name = "b"
youngs_modulus = 100e6
[structure]
material = "char"
[[initial_velocity]]
lo = [-1.0, 100e-6, -1.0]
hi = [1.0, 1.0, 1.0]
velocity = [0.0, 0.01, 0.0]
[output]
history_every_steps = 20
)";

TEST(RunStructure, ParticlesAndBondsFromTheStructureFile) {
  const fs::path st = dir() / "structure.h5", sc = dir() / "scene.toml";
  writeStructure(smallStructure(), st.string());
  std::ofstream(sc) << kScene;
  RunOptions o;
  o.scene = sc.string();
  o.structure = st.string();
  o.out = (dir() / "r.h5").string();
  o.quiet = true;
  const RunSummary s = runScene(o);
  EXPECT_EQ(s.particles, 6u);
  EXPECT_EQ(s.bonds, 7u);
  EXPECT_EQ(s.totalSteps, 200u);

  const Checkpoint cp = readCheckpoint(o.out);
  EXPECT_EQ(cp.state.bonds.restLength[0], 0.99 * 210e-6);
  EXPECT_EQ(cp.state.bonds.restLength[1], 210e-6);
  EXPECT_EQ(cp.state.particles.material[0], 1);  // "char"
  const double mass = 500.0 * 4.0 / 3.0 * 3.14159265358979323846 * 1e-12;
  EXPECT_NEAR(cp.state.particles.mass[0], mass, 1e-12 * mass);
  test::H5File h(o.out);
  const auto v0 = h.read("/snapshots/000000/particles/velocity");
  EXPECT_EQ(v0[1], 0.0);            // particle 0 (y = 0): outside the box
  EXPECT_EQ(v0[3 * 3 + 1], 0.01);   // particle 3 (y = 210 um): inside
  // The pre-stressed bond pushes: the bond energy is positive from the start.
  EXPECT_GT(h.read("/history/bond_energy")[0], 0.0);
  const std::string scene = h.stringAttr("/", "scene");
  EXPECT_NE(scene.find("sha256 = \""), std::string::npos);
  EXPECT_EQ(h.stringAttr("/", "structure_file"), st.string());

  // Restart from the stored scene (which names the structure and its checksum).
  RunOptions r = o;
  r.scene.clear();
  r.structure.clear();
  r.restart = o.out;
  r.out = (dir() / "r2.h5").string();
  EXPECT_EQ(runScene(r).steps, 0u);  // max_steps already reached
  // A different structure under the recorded name is refused.
  Structure other = smallStructure();
  other.radius[0] = 90e-6;
  writeStructure(other, st.string());
  EXPECT_THROW(runScene(r), InputError);
}

TEST(RunStructure, StructureWithoutParticlesInSceneNeedsAFile) {
  const fs::path sc = dir() / "nofile.toml";
  std::ofstream(sc) << kScene;
  RunOptions o;
  o.scene = sc.string();
  o.out = (dir() / "x.h5").string();
  o.quiet = true;
  try {
    runScene(o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--structure"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(o.out));
}

}  // namespace
}  // namespace pbpm
