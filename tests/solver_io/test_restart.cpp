// --restart: a run continued from a checkpoint ends in the same state, bit for bit, as the
// uninterrupted run (CPU backend). The scene exercises every piece of history a checkpoint must
// carry: bonds with incremental shear/bending/torsion (some break), frictional contacts with
// tangential history (bonded pairs overlap), rolling friction, a moving wall with its tangential
// history, gravity, local damping, neighbour-list rebuilds before and after the restart point.
// Also: the checkpoint written on SIGINT (the cancel flag) restarts just as well, from the scene
// stored in the file.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/progress.h"
#include "results_read.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

const char* kScene = R"(
format_version = 1
title = "restart test"
[physics]
gravity = [0.0, 0.0, -9.81]
[time]
dt = 2e-8
end_time = 8e-5
[[particle_material]]
name = "pellet"
[[bond_material]]
name = "weak"
normal_strength = 0.4e6
shear_strength = 0.4e6
[contact.particle]
restitution = 0.5
friction = 0.5
rolling_friction = 0.05
[contact.wall]
restitution = 0.6
friction = 0.4
[damping]
kind = "local"
coefficient = 0.02
[[wall]]
name = "floor"
point = [0.0, 0.0, -128e-6]
normal = [0.0, 0.0, 1.0]
velocity = [0.3, 0.0, 3.0]
[[block]]
size = [4, 3, 3]
radius = 130e-6
spacing = 259.7e-6
bond_radius = 40e-6
random_velocity = 1.5
seed = 3
bond_material = "weak"
[output]
history_every_steps = 50
snapshot_every_steps = 1000
checkpoint_every_steps = 700
)";

fs::path dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("pbpm_restart_" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

std::string writeScene(const std::string& name, const std::string& extra) {
  const fs::path p = dir() / name;
  std::ofstream(p) << kScene << extra;
  return p.string();
}

RunSummary run(const std::string& scene, const std::string& out, const std::string& restart = "") {
  RunOptions o;
  o.scene = scene;
  o.out = (dir() / out).string();
  o.restart = restart.empty() ? "" : (dir() / restart).string();
  o.quiet = true;
  return runScene(o);
}

template <class V>
bool sameBytes(const std::vector<V>& a, const std::vector<V>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(V)) == 0);
}

void expectSameState(const std::string& fa, const std::string& fb) {
  const Checkpoint a = readCheckpoint((dir() / fa).string()), b = readCheckpoint((dir() / fb).string());
  EXPECT_EQ(a.state.step, b.state.step);
  EXPECT_EQ(a.state.time, b.state.time);
  const auto& p = a.state.particles;
  const auto& q = b.state.particles;
  EXPECT_TRUE(sameBytes(p.position, q.position));
  EXPECT_TRUE(sameBytes(p.velocity, q.velocity));
  EXPECT_TRUE(sameBytes(p.angularVelocity, q.angularVelocity));
  EXPECT_TRUE(sameBytes(p.force, q.force));
  EXPECT_TRUE(sameBytes(p.torque, q.torque));
  EXPECT_TRUE(sameBytes(p.flags, q.flags));
  const auto& c = a.state.bonds;
  const auto& d = b.state.bonds;
  EXPECT_TRUE(sameBytes(c.axis, d.axis));
  EXPECT_TRUE(sameBytes(c.shearForce, d.shearForce));
  EXPECT_TRUE(sameBytes(c.bendingMoment, d.bendingMoment));
  EXPECT_TRUE(sameBytes(c.torsionMoment, d.torsionMoment));
  EXPECT_TRUE(sameBytes(c.status, d.status));
  EXPECT_TRUE(sameBytes(a.state.wallShear, b.state.wallShear));
  EXPECT_TRUE(sameBytes(a.state.walls.plane, b.state.walls.plane));
  // Contact history of the pairs in contact (the lists themselves may differ in pairs that are
  // listed but apart, whose history is zero).
  std::vector<std::pair<ParticlePair, Vec3d>> ca, cb;
  for (std::size_t k = 0; k < a.state.contacts.size(); ++k)
    if (!(a.state.contacts.shear[k] == Vec3d{})) ca.push_back({a.state.contacts.pair[k], a.state.contacts.shear[k]});
  for (std::size_t k = 0; k < b.state.contacts.size(); ++k)
    if (!(b.state.contacts.shear[k] == Vec3d{})) cb.push_back({b.state.contacts.pair[k], b.state.contacts.shear[k]});
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t k = 0; k < ca.size(); ++k) {
    EXPECT_TRUE(ca[k].first == cb[k].first);
    EXPECT_TRUE(ca[k].second == cb[k].second);
  }
  ASSERT_EQ(a.log.broken.size(), b.log.broken.size());
  for (std::size_t k = 0; k < a.log.broken.size(); ++k) {
    EXPECT_EQ(a.log.broken[k].step, b.log.broken[k].step);
    EXPECT_EQ(a.log.broken[k].bond, b.log.broken[k].bond);
  }
  EXPECT_EQ(a.log.energyBudget, b.log.energyBudget);
  // The history of the continued run is the uninterrupted one's, column by column.
  ASSERT_EQ(a.history.rows(), b.history.rows());
  for (std::size_t col = 0; col < a.history.columns.size(); ++col)
    EXPECT_TRUE(sameBytes(a.history.columns[col], b.history.columns[col])) << a.history.names[col];
}

TEST(Restart, ContinuedRunIsBitwiseTheUninterruptedOne) {
  const std::string full = writeScene("full.toml", "");
  const std::string half = writeScene("half.toml", "[stop]\nmax_steps = 250\n");
  const RunSummary a = run(full, "a.h5");
  const RunSummary b = run(half, "b.h5");
  ASSERT_EQ(a.stopReason, "end_time");
  ASSERT_EQ(b.stopReason, "max_steps");
  ASSERT_EQ(b.totalSteps, 250u);
  // The scene must be doing something worth checking: bonds break and contacts act.
  ASSERT_GT(a.brokenBonds, 0u);
  ASSERT_LT(a.brokenBonds, a.bonds);
  const Checkpoint mid = readCheckpoint((dir() / "b.h5").string());
  std::size_t touching = 0;
  for (const Vec3d& s : mid.state.contacts.shear) touching += !(s == Vec3d{});
  std::size_t onWall = 0;
  for (const Vec3d& s : mid.state.wallShear) onWall += !(s == Vec3d{});
  std::printf("restart point: step %llu, %zu contacts with tangential history, %zu on the wall, %zu bonds broken\n",
              static_cast<unsigned long long>(mid.state.step), touching, onWall, mid.log.broken.size());
  ASSERT_GT(touching, 0u);
  ASSERT_GT(onWall, 0u);

  const RunSummary c = run(full, "c.h5", "b.h5");
  EXPECT_EQ(c.steps, a.totalSteps - 250);
  expectSameState("a.h5", "c.h5");
  // The continued file holds the earlier snapshots too.
  test::H5File ha((dir() / "a.h5").string()), hc((dir() / "c.h5").string());
  EXPECT_EQ(ha.snapshots(), hc.snapshots());
  EXPECT_EQ(ha.read(ha.lastSnapshot() + "/particles/position"), hc.read(hc.lastSnapshot() + "/particles/position"));
}

TEST(Restart, InterruptedRunLeavesARestartableFile) {
  const std::string full = writeScene("full2.toml", "");
  run(full, "ref.h5");
  // SIGINT sets the cancel flag; the run stops after the step in progress and writes a checkpoint.
  Progress::setCancelled(true);
  const RunSummary i = run(full, "int.h5");
  Progress::setCancelled(false);
  EXPECT_EQ(i.stopReason, "interrupted");
  EXPECT_EQ(i.totalSteps, 1u);
  test::H5File h((dir() / "int.h5").string());
  EXPECT_EQ(h.attr("/", "complete"), 0.0);
  EXPECT_EQ(h.stringAttr("/", "stop_reason"), "interrupted");
  // Continue with the scene stored in the file (no --scene).
  run("", "cont.h5", "int.h5");
  expectSameState("ref.h5", "cont.h5");
}

TEST(Restart, BadRestartFileIsInputError) {
  const std::string full = writeScene("full3.toml", "");
  EXPECT_THROW(run(full, "x.h5", "missing.h5"), InputError);
  std::ofstream(dir() / "junk.h5") << "not hdf5";
  EXPECT_THROW(run(full, "x.h5", "junk.h5"), InputError);
  // A checkpoint of another scene (different particle count).
  run(full, "small.h5");
  const std::string other = (dir() / "other.toml").string();
  {
    std::string text = kScene;
    text.replace(text.find("size = [4, 3, 3]"), 16, "size = [3, 3, 3]");
    std::ofstream(other) << text;
  }
  EXPECT_THROW(run(other, "x.h5", "small.h5"), InputError);
  // Same particles, other dynamics (friction): refused, naming the difference.
  const std::string rough = (dir() / "rough.toml").string();
  {
    std::string text = kScene;
    text.replace(text.find("friction = 0.4"), 14, "friction = 0.9");
    std::ofstream(rough) << text;
  }
  try {
    run(rough, "x.h5", "small.h5");
    ADD_FAILURE() << "a scene with other dynamics continued a run";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("friction = 0.9"), std::string::npos) << e.what();
  }
  // A longer end time and other outputs are allowed.
  const std::string longer = writeScene("longer.toml", "");
  {
    std::string text = kScene;
    text.replace(text.find("end_time = 8e-5"), 15, "end_time = 9e-5");
    text.replace(text.find("history_every_steps = 50"), 24, "history_every_steps = 25");
    std::ofstream(longer) << text;
  }
  EXPECT_EQ(run(longer, "longer.h5", "small.h5").steps, 500u);
  EXPECT_FALSE(fs::exists(dir() / "x.h5"));
}

}  // namespace
}  // namespace pbpm
