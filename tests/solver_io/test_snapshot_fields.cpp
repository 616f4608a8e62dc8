// [output] snapshot_fields / snapshot_precision / snapshot_compression (docs/results.md): what a
// snapshot holds and how it is stored. Checked against the file itself (datasets present or not,
// their stored type and filters), the .xdmf sidecar (it lists exactly the datasets, with their
// stored precision, so ParaView reads float32 snapshots right), the values (float32 = the double
// values rounded once; compressed = identical), a restart that changes the selection (the copied
// snapshots are listed with the fields they hold), and bad settings (InputError naming the key).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/error.h"
#include "results_read.h"
#include "scratch_dir.h"
#include "solver/io/run.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

const char* kScene = R"(
format_version = 1
[time]
dt = 2e-8
end_time = 4e-6
[[particle_material]]
name = "pellet"
[[bond_material]]
name = "bond"
[[block]]
size = [4, 3, 3]
radius = 130e-6
spacing = 259.7e-6
bond_radius = 40e-6
random_velocity = 1.5
seed = 3
[output]
history_every_steps = 20
snapshot_every_steps = 50
checkpoint_every_steps = 100
)";

fs::path dir() {
  static const fs::path d = test::scratchDir("pbpm_snapfields_");
  return d;
}

std::string scene(const std::string& name, const std::string& output, const std::string& extra = "") {
  const fs::path p = dir() / name;
  std::string text = kScene;
  text.replace(text.find("[output]\n"), 9, "[output]\n" + output + "\n");
  std::ofstream(p) << text << extra;
  return p.string();
}

RunSummary run(const std::string& sceneFile, const std::string& out, const std::string& restart = "") {
  RunOptions o;
  o.scene = sceneFile;
  o.out = (dir() / out).string();
  o.restart = restart.empty() ? "" : (dir() / restart).string();
  o.quiet = true;
  return runScene(o);
}

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool exists(const std::string& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const bool e = H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0;
  H5Fclose(f);
  return e;
}

// Stored size of one value and the number of filters of a dataset.
std::pair<std::size_t, int> storage(const std::string& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  const hid_t t = H5Dget_type(d), p = H5Dget_create_plist(d);
  const std::pair<std::size_t, int> r{H5Tget_size(t), H5Pget_nfilters(p)};
  H5Pclose(p);
  H5Tclose(t);
  H5Dclose(d);
  H5Fclose(f);
  return r;
}

TEST(SnapshotFields, SelectionPrecisionAndCompression) {
  run(scene("all.toml", ""), "all.h5");
  run(scene("lean.toml", "snapshot_fields = [\"force\", \"fragment\"]\nsnapshot_precision = \"float\"\nsnapshot_compression = 4"),
      "lean.h5");
  const std::string all = (dir() / "all.h5").string(), lean = (dir() / "lean.h5").string();
  const std::string s = test::H5File::snapshot(1);
  // Always there; the selected ones; the others not.
  for (const char* f : {"/particles/position", "/particles/radius", "/particles/mass", "/particles/flags", "/bonds/radius",
                        "/bonds/broken", "/particles/force", "/particles/fragment"})
    EXPECT_TRUE(exists(lean, s + f)) << f;
  for (const char* f : {"/particles/velocity", "/particles/torque", "/particles/contact_force", "/bonds/shear_force",
                        "/bonds/status", "/bonds/rest_length"}) {
    EXPECT_FALSE(exists(lean, s + f)) << f;
    EXPECT_TRUE(exists(all, s + f)) << f;  // the default: every field
  }
  // float32, compressed (shuffle + deflate); the default file float64, real fields unfiltered.
  EXPECT_EQ(storage(lean, s + "/particles/position"), (std::pair<std::size_t, int>{4, 2}));
  EXPECT_EQ(storage(all, s + "/particles/position"), (std::pair<std::size_t, int>{8, 0}));
  EXPECT_EQ(storage(all, s + "/particles/flags").second, 2);  // integer fields: always compressed
  EXPECT_EQ(storage(all, "/topology/bond_pair").second, 2);
  // Values: the float32 ones are the float64 ones rounded once (the runs are identical).
  test::H5File a(all), b(lean);
  const std::vector<double> xa = a.read(s + "/particles/position"), xb = b.read(s + "/particles/position");
  ASSERT_EQ(xa.size(), xb.size());
  for (std::size_t k = 0; k < xa.size(); ++k) EXPECT_EQ(double(float(xa[k])), xb[k]);
  EXPECT_EQ(a.read(s + "/bonds/broken"), b.read(s + "/bonds/broken"));
  EXPECT_EQ(a.read("/topology/bond_pair"), b.read("/topology/bond_pair"));
  // The sidecar lists exactly what is there, with the stored precision.
  const std::string x = readText(dir() / "lean.xdmf");
  EXPECT_NE(x.find("Attribute Name=\"force\""), std::string::npos);
  EXPECT_EQ(x.find("Attribute Name=\"velocity\""), std::string::npos);
  EXPECT_EQ(x.find("Attribute Name=\"shear_force\""), std::string::npos);
  EXPECT_NE(x.find("Precision=\"4\" Format=\"HDF\">lean.h5:/snapshots/000001/particles/position"), std::string::npos);
  EXPECT_NE(readText(dir() / "all.xdmf").find("Attribute Name=\"shear_force\""), std::string::npos);
  // Smaller: this little block's snapshots are a few kB, so only the direction is asserted here
  // (bench/NOTES.md has the sizes and write times at 29 k particles).
  EXPECT_LT(fs::file_size(lean), fs::file_size(all));
}

TEST(SnapshotFields, RestartWithAnotherSelectionListsWhatEachSnapshotHolds) {
  run(scene("half.toml", "snapshot_fields = []", "[stop]\nmax_steps = 120\n"), "half.h5");
  const RunSummary c = run(scene("more.toml", "snapshot_fields = [\"velocity\"]"), "more.h5", "half.h5");
  EXPECT_EQ(c.stopReason, "end_time");
  const std::string f = (dir() / "more.h5").string();
  EXPECT_FALSE(exists(f, test::H5File::snapshot(1) + "/particles/velocity"));  // copied from half.h5
  EXPECT_TRUE(exists(f, test::H5File::snapshot(3) + "/particles/velocity"));   // written by the continued run
  const std::string x = readText(dir() / "more.xdmf");
  const std::size_t s1 = x.find("snapshot 1\""), s3 = x.find("snapshot 3\""), s4 = x.find("snapshot 4\"");
  ASSERT_NE(s3, std::string::npos);
  EXPECT_EQ(x.substr(s1, s3 - s1).find("\"velocity\""), std::string::npos);
  EXPECT_NE(x.substr(s3, s4 - s3).find("\"velocity\""), std::string::npos);
  // A restart's scene may change [output]; a name it does not have is refused before the first
  // step, as in a fresh run.
  try {
    run(scene("typo.toml", "snapshot_fields = [\"velocty\"]"), "typo.h5", "half.h5");
    ADD_FAILURE() << "a restart with an unknown snapshot field ran";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'velocty' is not a snapshot field"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir() / "typo.h5"));
}

TEST(SnapshotFields, BadSettingsAreInputErrors) {
  const auto expectError = [](const std::string& output, const std::string& needle) {
    try {
      run(scene("bad.toml", output), "bad.h5");
      ADD_FAILURE() << output << ": no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir() / "bad.h5")) << output;
  };
  expectError("snapshot_fields = [\"speed\"]", "'speed' is not a snapshot field");
  expectError("snapshot_fields = [\"temperature\"]", "'temperature' is not a snapshot field");  // no transport here
  expectError("snapshot_fields = \"force\"", "output.snapshot_fields");
  expectError("snapshot_fields = [3]", "output.snapshot_fields[0]");
  expectError("snapshot_precision = \"half\"", "output.snapshot_precision");
  expectError("snapshot_compression = 12", "output.snapshot_compression");
}

}  // namespace
}  // namespace pbpm
