// --restart: a run continued from a checkpoint ends in the same state, bit for bit, as the
// uninterrupted run (CPU backend). The scene exercises every piece of history a checkpoint must
// carry: bonds with incremental shear/bending/torsion (some break), frictional contacts with
// tangential history (bonded pairs overlap), rolling friction, a moving wall with its tangential
// history, gravity, local damping, neighbour-list rebuilds before and after the restart point.
// Also: the checkpoint written on SIGINT (the cancel flag) restarts just as well, from the scene
// stored in the file; and the same for a float run (its state is written in double and converted
// back exactly), whose precision a restart keeps.
#include <gtest/gtest.h>
#include <hdf5.h>


#include <algorithm>
#include <cstring>
#include <tuple>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/progress.h"
#include "results_read.h"
#include "scratch_dir.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"
#include "same_bytes.h"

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
  static const fs::path d = test::scratchDir("pbpm_restart_");
  return d;
}

std::string writeScene(const std::string& name, const std::string& extra) {
  const fs::path p = dir() / name;
  std::ofstream(p) << kScene << extra;
  return p.string();
}

RunSummary run(const std::string& scene, const std::string& out, const std::string& restart = "",
               const std::string& precision = "") {
  RunOptions o;
  o.scene = scene;
  o.out = (dir() / out).string();
  o.restart = restart.empty() ? "" : (dir() / restart).string();
  o.precision = precision;
  o.quiet = true;
  return runScene(o);
}

using test::sameBytes;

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

// The scene run to its end (<p>a.h5), to step 250 (<p>b.h5), and from b's checkpoint to the end
// (<p>c.h5, in the checkpoint's precision): checks that the scene breaks some bonds and has contact
// and wall history at the restart point, and that c is a bit for bit, earlier snapshots included.
struct ContinuedRun {
  RunSummary a, b, c;
  Checkpoint mid;
};

void continuedRun(const std::string& p, const std::string& precision, ContinuedRun& r) {
  const std::string full = writeScene(p + "full.toml", "");
  const std::string half = writeScene(p + "half.toml", "[stop]\nmax_steps = 250\n");
  r.a = run(full, p + "a.h5", "", precision);
  r.b = run(half, p + "b.h5", "", precision);
  ASSERT_EQ(r.a.stopReason, "end_time");
  ASSERT_EQ(r.b.stopReason, "max_steps");
  ASSERT_EQ(r.b.totalSteps, 250u);
  // The scene must be doing something worth checking: bonds break and contacts act.
  ASSERT_GT(r.a.brokenBonds, 0u);
  ASSERT_LT(r.a.brokenBonds, r.a.bonds);
  r.mid = readCheckpoint((dir() / (p + "b.h5")).string());
  std::size_t touching = 0, onWall = 0;
  for (const Vec3d& s : r.mid.state.contacts.shear) touching += !(s == Vec3d{});
  for (const Vec3d& s : r.mid.state.wallShear) onWall += !(s == Vec3d{});
  std::printf("restart point (%s): step %llu, %zu contacts with tangential history, %zu on the wall, %zu bonds broken\n",
              r.a.precision.c_str(), static_cast<unsigned long long>(r.mid.state.step), touching, onWall,
              r.mid.log.broken.size());
  ASSERT_GT(touching, 0u);
  ASSERT_GT(onWall, 0u);
  r.c = run(full, p + "c.h5", p + "b.h5");
  EXPECT_EQ(r.c.steps, r.a.totalSteps - 250);
  expectSameState(p + "a.h5", p + "c.h5");
  test::H5File ha((dir() / (p + "a.h5")).string()), hc((dir() / (p + "c.h5")).string());
  EXPECT_EQ(ha.snapshots(), hc.snapshots());
  EXPECT_EQ(ha.read(ha.lastSnapshot() + "/particles/position"), hc.read(hc.lastSnapshot() + "/particles/position"));
}

TEST(Restart, ContinuedRunIsBitwiseTheUninterruptedOne) {
  ContinuedRun r;
  ASSERT_NO_FATAL_FAILURE(continuedRun("", "", r));
}

// Every real of a checkpoint is a float widened to double (the state of a float run).
bool allFloats(const Checkpoint& c) {
  const auto ok = [](double v) { return double(float(v)) == v; };
  const auto okv = [&](const std::vector<Vec3d>& v) {
    return std::all_of(v.begin(), v.end(), [&](const Vec3d& x) { return ok(x.x) && ok(x.y) && ok(x.z); });
  };
  const auto oks = [&](const std::vector<double>& v) { return std::all_of(v.begin(), v.end(), ok); };
  const auto& p = c.state.particles;
  const auto& b = c.state.bonds;
  return okv(p.position) && okv(p.velocity) && okv(p.angularVelocity) && okv(p.force) && okv(p.torque) &&
         oks(p.radius) && oks(p.mass) && oks(p.inertia) && oks(b.radius) && oks(b.restLength) &&
         okv(b.shearForce) && okv(b.bendingMoment) && oks(b.torsionMoment) && okv(c.state.contacts.shear) &&
         okv(c.state.wallShear);
}

TEST(Restart, FloatContinuedRunIsBitwiseTheUninterruptedOne) {
  ContinuedRun r;
  ASSERT_NO_FATAL_FAILURE(continuedRun("f", "float", r));
  ASSERT_EQ(r.a.precision, "float");
  EXPECT_EQ(r.mid.precision, "float");
  EXPECT_TRUE(allFloats(r.mid)) << "the checkpoint of a float run holds values that are not floats";
  // Without --precision the restart took the checkpoint's (float).
  EXPECT_EQ(r.c.precision, "float");
  EXPECT_EQ(test::H5File((dir() / "fc.h5").string()).stringAttr("/", "precision"), "float");
  // Giving it explicitly is the same run.
  const std::string full = (dir() / "ffull.toml").string();
  run(full, "fd.h5", "fb.h5", "float");
  expectSameState("fa.h5", "fd.h5");
  // The float run is not the double one (so the checks above compared float runs).
  run(full, "fdouble.h5");
  const Checkpoint x = readCheckpoint((dir() / "fa.h5").string()), y = readCheckpoint((dir() / "fdouble.h5").string());
  EXPECT_EQ(y.precision, "double");
  EXPECT_FALSE(sameBytes(x.state.particles.position, y.state.particles.position));
  EXPECT_FALSE(allFloats(y));
}

// A mixed-precision run (bonds in float, particles in double) continues bit for bit in mixed: the
// checkpoint says "mixed", its bond springs are floats widened, its positions are not.
TEST(Restart, MixedContinuedRunIsBitwiseTheUninterruptedOne) {
  ContinuedRun r;
  ASSERT_NO_FATAL_FAILURE(continuedRun("m", "mixed", r));
  EXPECT_EQ(r.mid.precision, "mixed");
  EXPECT_EQ(r.c.precision, "mixed");
  const auto& b = r.mid.state.bonds;
  const auto isFloat = [](double v) { return double(float(v)) == v; };
  EXPECT_TRUE(std::all_of(b.torsionMoment.begin(), b.torsionMoment.end(), isFloat));
  EXPECT_TRUE(std::all_of(b.shearForce.begin(), b.shearForce.end(),
                          [&](const Vec3d& x) { return isFloat(x.x) && isFloat(x.y) && isFloat(x.z); }));
  EXPECT_FALSE(allFloats(r.mid));  // the particles are double
  // --precision double on the mixed checkpoint is refused like any other precision
  try {
    run((dir() / "mfull.toml").string(), "mx.h5", "mb.h5", "double");
    ADD_FAILURE() << "--precision double continued a mixed run";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ran in precision mixed"), std::string::npos) << e.what();
  }
}

TEST(Restart, PrecisionOtherThanTheCheckpointsIsInputError) {
  const std::string half = writeScene("phalf.toml", "[stop]\nmax_steps = 20\n");
  const std::string full = writeScene("pfull.toml", "");
  run(half, "pf.h5", "", "float");
  run(half, "pd.h5", "", "double");
  for (const auto& [from, precision, other] : {std::tuple{"pf.h5", "double", "float"}, std::tuple{"pd.h5", "float", "double"}}) {
    try {
      run(full, "px.h5", from, precision);
      ADD_FAILURE() << "--precision " << precision << " continued a " << other << " run";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(std::string("--precision ") + precision), std::string::npos) << m;
      EXPECT_NE(m.find(std::string("ran in precision ") + other), std::string::npos) << m;
    }
  }
  EXPECT_FALSE(fs::exists(dir() / "px.h5"));
  EXPECT_THROW(run(full, "px.h5", "", "half"), InputError);
  // A results file of before float runs (no root precision, /checkpoint precision = "float64") is a
  // double run's.
  fs::copy_file(dir() / "pd.h5", dir() / "legacy.h5", fs::copy_options::overwrite_existing);
  {
    const hid_t f = H5Fopen((dir() / "legacy.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Adelete(f, "precision"), 0);
    const hid_t c = H5Gopen2(f, "checkpoint", H5P_DEFAULT);
    ASSERT_GE(H5Adelete(c, "precision"), 0);
    const hid_t t = H5Tcopy(H5T_C_S1), sp = H5Screate(H5S_SCALAR);
    H5Tset_size(t, H5T_VARIABLE);
    const hid_t a = H5Acreate2(c, "precision", t, sp, H5P_DEFAULT, H5P_DEFAULT);
    const char* v = "float64";
    ASSERT_GE(H5Awrite(a, t, &v), 0);
    H5Aclose(a), H5Sclose(sp), H5Tclose(t), H5Gclose(c), H5Fclose(f);
  }
  EXPECT_EQ(readCheckpoint((dir() / "legacy.h5").string()).precision, "double");
  EXPECT_THROW(run(full, "px.h5", "legacy.h5", "float"), InputError);
  EXPECT_EQ(run(full, "pe.h5", "legacy.h5").precision, "double");
  EXPECT_FALSE(fs::exists(dir() / "px.h5"));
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

// Overwrites the first rows of dataset `name` of `file` with 1e300 (a checkpoint written in part).
void tear(const fs::path& file, const std::string& name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  ASSERT_GE(d, 0) << name;
  const hid_t sp = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  std::vector<double> v(dims[0] * 3);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  for (std::size_t k = 0; k < v.size() / 3; ++k) v[k] = 1e300;
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
}

// Checkpoints go into two slots and the root attribute checkpoint_slot names the complete one: a
// checkpoint torn while being written (its slot not yet committed) leaves the previous one in
// force, which restarts bit for bit; damage to the committed one fails its checksum (exit 2).
TEST(Restart, TornCheckpointKeepsThePreviousAndDamageIsRefused) {
  std::string text = kScene;
  text.replace(text.find("checkpoint_every_steps = 700"), 28, "checkpoint_every_steps = 100");
  const std::string full = (dir() / "torn-full.toml").string(), half = (dir() / "torn-half.toml").string();
  std::ofstream(full) << text;
  std::ofstream(half) << text + "[stop]\nmax_steps = 250\n";
  run(full, "torn-a.h5");
  run(half, "torn-b.h5");
  test::H5File hb((dir() / "torn-b.h5").string());
  const std::string committed = hb.stringAttr("/", "checkpoint_slot");
  ASSERT_TRUE(committed == "checkpoint_a" || committed == "checkpoint_b");
  const std::string other = committed == "checkpoint_a" ? "checkpoint_b" : "checkpoint_a";
  EXPECT_EQ(hb.attr("/" + committed, "step"), 250.0);
  EXPECT_EQ(hb.attr("/" + other, "step"), 200.0);  // the one before
  fs::copy_file(dir() / "torn-b.h5", dir() / "torn-t.h5", fs::copy_options::overwrite_existing);
  ASSERT_NO_FATAL_FAILURE(tear(dir() / "torn-t.h5", "/" + other + "/particles/position"));
  run(full, "torn-c.h5", "torn-t.h5");
  expectSameState("torn-a.h5", "torn-c.h5");
  fs::copy_file(dir() / "torn-b.h5", dir() / "torn-d.h5", fs::copy_options::overwrite_existing);
  ASSERT_NO_FATAL_FAILURE(tear(dir() / "torn-d.h5", "/" + committed + "/particles/position"));
  try {
    run(full, "torn-x.h5", "torn-d.h5");
    ADD_FAILURE() << "a damaged checkpoint was restarted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("torn-d.h5"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir() / "torn-x.h5"));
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
