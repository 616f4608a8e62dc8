// structure.h5 I/O: bit-exact round trips, byte-identical rewrites, the XDMF sidecar, and one
// InputError per kind of bad file (created here with the HDF5 C++ API), naming file and dataset.
#include <gtest/gtest.h>
#include <unistd.h>

#include <H5Cpp.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "common/error.h"
#include "structure/structure_io.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

Structure randomStructure(std::size_t n, std::size_t m, bool externalArea, unsigned seed = 7) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coord(-3e-3, 3e-3), rad(50e-6, 150e-6);
  std::uniform_int_distribution<std::int64_t> idx(0, std::int64_t(n) - 1);
  Structure s;
  s.voxelSize = 6.5e-6;
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) s.position.push_back(coord(rng));
    s.radius.push_back(rad(rng));
    if (externalArea) s.externalArea.push_back(i % 3 ? 0.0 : rad(rng) * rad(rng));
  }
  std::set<std::pair<std::int64_t, std::int64_t>> used;  // each pair once (validateStructure)
  for (std::size_t b = 0; b < m; ++b) {
    std::int64_t i = idx(rng), j = idx(rng);
    if (i == j) j = (i + 1) % std::int64_t(n);
    if (i > j) std::swap(i, j);
    while (!used.insert({i, j}).second) j = j + 1 < std::int64_t(n) && j + 1 != i ? j + 1 : (i + 1) % std::int64_t(n);
    s.pair.push_back(i);
    s.pair.push_back(j);
    s.bondRadius.push_back(rad(rng) * 0.5 * std::min(s.radius[i], s.radius[j]) / 150e-6);  // no wider than its particles
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += std::pow(s.position[3 * i + k] - s.position[3 * j + k], 2);
    s.bondLength0.push_back(std::sqrt(d2));
  }
  s.attributes = {{"seed", "12345"},
                  {"source_volume", "pellet 01 (µCT).tif"},
                  {"source_sha256", std::string(64, 'a')},
                  {"bond_gap_max", "1.3e-4"}};
  return s;
}

class StructureIo : public ::testing::Test {
protected:
  void SetUp() override {
    dir = fs::temp_directory_path() /
          ("pbpm_sio_" +
           std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
           std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string file(const std::string& name) const { return (dir / name).string(); }
  fs::path dir;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}

void expectSame(const Structure& a, const Structure& b) {
  // Bit-exact: compare the bytes, so that -0.0 vs 0.0 or a last-bit change would fail.
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  EXPECT_TRUE(same(a.position, b.position));
  EXPECT_TRUE(same(a.radius, b.radius));
  EXPECT_TRUE(same(a.externalArea, b.externalArea));
  EXPECT_TRUE(same(a.pair, b.pair));
  EXPECT_TRUE(same(a.bondRadius, b.bondRadius));
  EXPECT_TRUE(same(a.bondLength0, b.bondLength0));
  EXPECT_EQ(a.voxelSize, b.voxelSize);
  EXPECT_EQ(a.attributes, b.attributes);
}

TEST_F(StructureIo, RoundTripBitExactWithExternalArea) {
  const Structure s = randomStructure(500, 2000, true);
  writeStructure(s, file("s.h5"));
  expectSame(s, readStructure(file("s.h5")));
}

TEST_F(StructureIo, RoundTripBitExactWithoutExternalArea) {
  const Structure s = randomStructure(500, 2000, false);
  writeStructure(s, file("s.h5"));
  const Structure r = readStructure(file("s.h5"));
  EXPECT_TRUE(r.externalArea.empty());
  expectSame(s, r);
  H5::H5File f(file("s.h5"), H5F_ACC_RDONLY);
  EXPECT_FALSE(f.nameExists("/particles/external_area"));
}

// Above 64k elements the arrays are chunked and compressed: that path must be bit-exact too.
TEST_F(StructureIo, RoundTripCompressedArrays) {
  const Structure s = randomStructure(30000, 100000, true);
  writeStructure(s, file("big.h5"));
  expectSame(s, readStructure(file("big.h5")));
  H5::H5File f(file("big.h5"), H5F_ACC_RDONLY);
  EXPECT_EQ(f.openDataSet("/bonds/pair").getCreatePlist().getLayout(), H5D_CHUNKED);
  EXPECT_EQ(f.openDataSet("/particles/radius").getCreatePlist().getLayout(), H5D_CONTIGUOUS);
}

TEST_F(StructureIo, NoBondsRoundTrip) {
  const Structure s = randomStructure(10, 0, false);
  writeStructure(s, file("s.h5"));
  expectSame(s, readStructure(file("s.h5")));
  EXPECT_EQ(slurp(dir / "s.xdmf").find("bonds"), std::string::npos);
}

TEST_F(StructureIo, RootAttributesAndUnits) {
  writeStructure(randomStructure(20, 30, true), file("s.h5"));
  H5::H5File f(file("s.h5"), H5F_ACC_RDONLY);
  auto str = [](const H5::H5Object& o, const char* name) {
    H5::Attribute a = o.openAttribute(name);
    std::string v;
    a.read(a.getStrType(), v);
    return v;
  };
  EXPECT_EQ(str(f, "units"), "SI (m, m^2)");
  EXPECT_EQ(str(f, "format"), "pelletbpm-structure");
  EXPECT_EQ(str(f, "source_volume"), "pellet 01 (µCT).tif");
  double vs = 0;
  f.openAttribute("voxel_size").read(H5::PredType::NATIVE_DOUBLE, &vs);
  EXPECT_EQ(vs, 6.5e-6);
  long long version = 0;
  f.openAttribute("format_version").read(H5::PredType::NATIVE_LLONG, &version);
  EXPECT_EQ(version, 1);
  EXPECT_EQ(str(f.openDataSet("/particles/position"), "units"), "m");
  EXPECT_EQ(str(f.openDataSet("/particles/external_area"), "units"), "m^2");
  EXPECT_EQ(str(f.openDataSet("/bonds/pair"), "units"), "1");
  EXPECT_EQ(str(f.openDataSet("/bonds/length0"), "units"), "m");
}

// "Same seed -> identical structure file": no timestamps may leak into the file, so two writes
// more than a second apart (HDF5 times have 1 s resolution) must give the same bytes.
TEST_F(StructureIo, IdenticalBytesForTheSameStructure) {
  const Structure s = randomStructure(30000, 70000, true);
  writeStructure(s, file("a.h5"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  writeStructure(s, file("b.h5"));
  const std::string a = slurp(dir / "a.h5"), b = slurp(dir / "b.h5");
  EXPECT_GT(a.size(), 0u);
  EXPECT_TRUE(a == b) << "structure files differ";
  writeStructure(s, file("a.h5"));  // overwriting an existing file
  EXPECT_TRUE(slurp(dir / "a.h5") == a);
}

// Minimal XML check: tags balance, and every DataItem's "file.h5:/dataset" exists with its
// Dimensions.
struct DataItem {
  std::string dims, ref;
};
std::vector<DataItem> parseXdmf(const std::string& xml) {
  std::vector<std::string> open;
  std::vector<DataItem> items;
  std::size_t at = 0;
  while ((at = xml.find('<', at)) != std::string::npos) {
    std::size_t end = xml.find('>', at);
    EXPECT_NE(end, std::string::npos) << "unterminated tag";
    if (end == std::string::npos) break;
    const std::string tag = xml.substr(at + 1, end - at - 1);
    if (tag[0] == '?' || tag[0] == '!') {
    } else if (tag[0] == '/') {
      EXPECT_FALSE(open.empty());
      if (open.empty()) break;
      EXPECT_EQ(open.back(), tag.substr(1)) << "mismatched closing tag";
      open.pop_back();
    } else {
      const std::string name = tag.substr(0, tag.find_first_of(" \n/"));
      EXPECT_EQ(std::count(tag.begin(), tag.end(), '"') % 2, 0)
          << "unbalanced quotes in <" << tag << ">";
      if (tag.back() != '/') open.push_back(name);
      if (name == "DataItem") {
        const std::size_t d = tag.find("Dimensions=\"") + 12;
        const std::size_t close = xml.find("</DataItem>", end);
        items.push_back(
            {tag.substr(d, tag.find('"', d) - d), xml.substr(end + 1, close - end - 1)});
      }
    }
    at = end + 1;
  }
  EXPECT_TRUE(open.empty()) << "unclosed elements";
  return items;
}

void checkXdmf(const fs::path& xdmf, const std::vector<std::string>& wantRefs) {
  const std::string xml = slurp(xdmf);
  const auto items = parseXdmf(xml);
  std::vector<std::string> refs;
  for (const auto& it : items) {
    const std::size_t colon = it.ref.find(':');
    ASSERT_NE(colon, std::string::npos) << it.ref;
    const std::string h5 = it.ref.substr(0, colon), ds = it.ref.substr(colon + 1);
    EXPECT_EQ(h5, xdmf.stem().string() + ".h5") << "file name relative to the .xdmf";
    H5::H5File f((xdmf.parent_path() / h5).string(), H5F_ACC_RDONLY);
    ASSERT_TRUE(f.nameExists(ds)) << ds;
    H5::DataSpace space = f.openDataSet(ds).getSpace();
    hsize_t dims[2] = {};
    const int rank = space.getSimpleExtentDims(dims);
    std::string d = std::to_string(dims[0]);
    if (rank == 2) d += " " + std::to_string(dims[1]);
    EXPECT_EQ(it.dims, d) << ds;
    refs.push_back(ds);
  }
  EXPECT_EQ(refs, wantRefs);
}

TEST_F(StructureIo, XdmfReferencesExistingDatasets) {
  writeStructure(randomStructure(300, 800, true), file("pellet.h5"));
  ASSERT_TRUE(fs::exists(dir / "pellet.xdmf"));
  checkXdmf(dir / "pellet.xdmf",
            {"/xdmf/polyvertex", "/particles/position", "/particles/radius",
             "/particles/external_area", "/bonds/pair", "/bonds/radius", "/bonds/length0"});
  const std::string xml = slurp(dir / "pellet.xdmf");
  EXPECT_NE(xml.find("TopologyType=\"Polyvertex\" NumberOfElements=\"300\""), std::string::npos);
  EXPECT_NE(xml.find("TopologyType=\"Polyline\" NumberOfElements=\"800\" NodesPerElement=\"2\""),
            std::string::npos);
  EXPECT_NE(xml.find("<xi:include "
                     "xpointer=\"xpointer(/Xdmf/Domain/Grid/Grid[@Name='particles']/Geometry)\"/>"),
            std::string::npos);
  for (const char* field : {"\"radius\"", "\"external_area\"", "\"bond_radius\"", "\"length0\""})
    EXPECT_NE(xml.find(std::string("Attribute Name=") + field), std::string::npos) << field;

  writeStructure(randomStructure(300, 800, false), file("plain.h5"));
  checkXdmf(dir / "plain.xdmf", {"/xdmf/polyvertex", "/particles/position", "/particles/radius",
                                 "/bonds/pair", "/bonds/radius", "/bonds/length0"});
}

// ---------------------------------------------------------------------------------------------
// Bad input

// Expects readStructure(path) to throw InputError whose message contains every `needle`.
void expectReadError(const std::string& path, std::vector<std::string> needles) {
  needles.push_back(path);
  try {
    readStructure(path);
    ADD_FAILURE() << "no InputError for " << needles.front();
  } catch (const InputError& e) {
    for (const auto& n : needles)
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
          << "'" << n << "' not in: " << e.what();
  }
}

template <class T>
void putDataset(H5::H5File& f, const std::string& path, const H5::PredType& type,
                std::vector<hsize_t> dims, const std::vector<T>& data) {
  if (f.nameExists(path)) f.unlink(path);
  H5::DataSet d = f.createDataSet(path, type, H5::DataSpace(int(dims.size()), dims.data()));
  if (!data.empty()) d.write(data.data(), type);
}

class StructureIoBad : public StructureIo {
protected:
  // A valid file with 20 particles and 30 bonds, then `edit` applied with the C++ API.
  std::string make(const std::function<void(H5::H5File&)>& edit) {
    const std::string p = file("bad.h5");
    writeStructure(randomStructure(20, 30, true), p);
    H5::H5File f(p, H5F_ACC_RDWR);
    edit(f);
    return p;
  }
  std::vector<double> doubles(std::size_t n, double v = 1e-4) { return std::vector<double>(n, v); }
};

TEST_F(StructureIoBad, MissingFileAndNotHdf5) {
  expectReadError(file("nope.h5"), {"does not exist"});
  { std::ofstream(dir / "text.h5") << "not hdf5\n"; }
  expectReadError(file("text.h5"), {"not an HDF5 file"});
}

TEST_F(StructureIoBad, MissingDatasets) {
  for (const char* ds : {"/particles/position", "/particles/radius", "/bonds/pair", "/bonds/radius",
                         "/bonds/length0"})
    expectReadError(make([&](H5::H5File& f) { f.unlink(ds); }), {ds, "missing"});
  expectReadError(make([](H5::H5File& f) { f.unlink("/bonds"); }), {"/bonds/pair", "missing"});
}

TEST_F(StructureIoBad, WrongShapes) {
  using P = H5::PredType;
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/particles/position", P::NATIVE_DOUBLE, {20, 2}, doubles(40));
                  }),
                  {"/particles/position", "20 x 2", "rows x 3"});
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/particles/position", P::NATIVE_DOUBLE, {60}, doubles(60));
                  }),
                  {"/particles/position", "shape 60"});
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/particles/radius", P::NATIVE_DOUBLE, {19}, doubles(19));
                  }),
                  {"/particles/radius", "19 rows", "expected 20"});
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/particles/radius", P::NATIVE_DOUBLE, {20, 1}, doubles(20));
                  }),
                  {"/particles/radius", "20 x 1"});
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/particles/external_area", P::NATIVE_DOUBLE, {21}, doubles(21));
                  }),
                  {"/particles/external_area", "21 rows"});
  expectReadError(
      make([&](H5::H5File& f) {
        putDataset(f, "/bonds/pair", P::NATIVE_INT64, {30, 3}, std::vector<std::int64_t>(90, 1));
      }),
      {"/bonds/pair", "30 x 3", "rows x 2"});
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/bonds/radius", P::NATIVE_DOUBLE, {31}, doubles(31));
                  }),
                  {"/bonds/radius", "31 rows", "expected 30"});
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/bonds/length0", P::NATIVE_DOUBLE, {29}, doubles(29));
                  }),
                  {"/bonds/length0", "29 rows"});
}

// A few-kB file declaring 10^9 particles (HDF5 allocates storage late, so the file stays small):
// refused with the memory estimate before the 24 GB are allocated (issue 11).
TEST_F(StructureIoBad, DeclaredRowsBeyondMemory) {
  using P = H5::PredType;
  const std::string p = make([&](H5::H5File& f) {
    putDataset(f, "/particles/position", P::NATIVE_DOUBLE, {1000000000ull, 3}, std::vector<double>{});
  });
  EXPECT_LT(std::filesystem::file_size(p), 1u << 20);
  expectReadError(p, {"/particles/position", "declares 1000000000 rows", "GB"});
}

TEST_F(StructureIoBad, WrongTypeClass) {
  using P = H5::PredType;
  expectReadError(make([](H5::H5File& f) {
                    putDataset(f, "/particles/radius", P::NATIVE_INT, {20},
                               std::vector<int>(20, 1));
                  }),
                  {"/particles/radius", "type class", "float"});
  expectReadError(make([&](H5::H5File& f) {
                    putDataset(f, "/bonds/pair", P::NATIVE_DOUBLE, {30, 2}, doubles(60, 1.0));
                  }),
                  {"/bonds/pair", "type class", "integer"});
  expectReadError(make([](H5::H5File& f) {
                    f.unlink("/bonds/length0");
                    H5::StrType t(H5::PredType::C_S1, 8);
                    hsize_t n = 30;
                    f.createDataSet("/bonds/length0", t, H5::DataSpace(1, &n));
                  }),
                  {"/bonds/length0", "type class"});
}

TEST_F(StructureIoBad, BadValues) {
  using P = H5::PredType;
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  auto withValue = [&](const char* ds, std::size_t n, std::size_t at, double v) {
    return make([=, this](H5::H5File& f) {
      auto d = doubles(n);
      d[at] = v;
      putDataset(f, ds, P::NATIVE_DOUBLE,
                 n == 60 ? std::vector<hsize_t>{20, 3} : std::vector<hsize_t>{n}, d);
    });
  };
  expectReadError(withValue("/particles/radius", 20, 3, nan), {"/particles/radius[3]", "nan"});
  expectReadError(withValue("/particles/radius", 20, 5, -1e-5),
                  {"/particles/radius[5]", "-1e-05", "> 0"});
  expectReadError(withValue("/particles/position", 60, 7, inf), {"/particles/position[7]", "inf"});
  expectReadError(withValue("/particles/external_area", 20, 2, -1.0),
                  {"/particles/external_area[2]"});
  expectReadError(withValue("/bonds/radius", 30, 4, -2e-5), {"/bonds/radius[4]"});
  expectReadError(withValue("/bonds/length0", 30, 0, nan), {"/bonds/length0[0]"});
  // finite but absurd: a position of 1.5e308 m (every distance from it overflows), a bond wider
  // than its particles (make()'s particles are 50-150 um), a pair twice
  expectReadError(withValue("/particles/position", 60, 7, 1.5e308), {"/particles/position[7]", "within +-1000 m"});
  expectReadError(make([&](H5::H5File& f) {
                    auto d = doubles(30, 1e-5);
                    d[4] = 1e-3;
                    putDataset(f, "/bonds/radius", P::NATIVE_DOUBLE, {30}, d);
                  }),
                  {"/bonds/radius[4]", "wider than particle"});
  expectReadError(make([](H5::H5File& f) {
                    H5::DataSet d = f.openDataSet("/bonds/pair");
                    std::vector<std::int64_t> p(60);
                    d.read(p.data(), H5::PredType::NATIVE_INT64);
                    p[2] = p[1], p[3] = p[0];  // bond 1 = bond 0 reversed
                    d.write(p.data(), H5::PredType::NATIVE_INT64);
                  }),
                  {"/bonds/pair[0] and [1]", "at most once"});
}

TEST_F(StructureIoBad, BadBondIndices) {
  auto pairs = [&](std::int64_t i, std::int64_t j) {
    return make([=](H5::H5File& f) {
      std::vector<std::int64_t> p(60);
      for (int b = 0; b < 30; ++b) p[2 * b] = b % 19, p[2 * b + 1] = b % 19 + 1;
      p[2 * 11] = i, p[2 * 11 + 1] = j;
      putDataset(f, "/bonds/pair", H5::PredType::NATIVE_INT64, {30, 2}, p);
    });
  };
  expectReadError(pairs(3, 20), {"/bonds/pair[11]", "(3, 20)", "[0, 20)"});
  expectReadError(pairs(-1, 4), {"/bonds/pair[11]", "[0, 20)"});
  expectReadError(pairs(6, 6), {"/bonds/pair[11]", "self-bond"});
}

TEST_F(StructureIoBad, RootAttributes) {
  expectReadError(make([](H5::H5File& f) { f.removeAttr("voxel_size"); }),
                  {"voxel_size", "missing"});
  expectReadError(
      make([](H5::H5File& f) {
        f.removeAttr("voxel_size");
        H5::StrType t(H5::PredType::C_S1, 4);
        f.createAttribute("voxel_size", t, H5::DataSpace()).write(t, std::string("6um"));
      }),
      {"voxel_size", "not a single number", "float64"});
  expectReadError(make([](H5::H5File& f) {
                    f.removeAttr("voxel_size");
                    double v = -1;
                    f.createAttribute("voxel_size", H5::PredType::NATIVE_DOUBLE, H5::DataSpace())
                        .write(H5::PredType::NATIVE_DOUBLE, &v);
                  }),
                  {"voxel_size", "-1"});
  expectReadError(make([](H5::H5File& f) {
                    f.removeAttr("format");
                    H5::StrType t(H5::PredType::C_S1, 5);
                    f.createAttribute("format", t, H5::DataSpace()).write(t, std::string("other"));
                  }),
                  {"format", "other"});
  expectReadError(make([](H5::H5File& f) {
                    H5::DataSet d = f.openDataSet("/particles/radius");
                    d.removeAttr("units");
                    H5::StrType t(H5::PredType::C_S1, 2);
                    d.createAttribute("units", t, H5::DataSpace()).write(t, std::string("mm"));
                  }),
                  {"/particles/radius", "units 'mm'"});
}

// Files from other tools (h5py, MATLAB) may use float32, int32 indices, fixed-length strings and
// numeric provenance attributes: they convert instead of failing.
TEST_F(StructureIo, AcceptsOtherTypesFromOtherTools) {
  const std::string p = file("other.h5");
  {
    H5::H5File f(p, H5F_ACC_TRUNC);
    f.createGroup("/particles");
    f.createGroup("/bonds");
    putDataset(f, "/particles/position", H5::PredType::NATIVE_FLOAT, {3, 3},
               std::vector<float>{0, 0, 0, 1e-4f, 0, 0, 0, 1e-4f, 0});
    putDataset(f, "/particles/radius", H5::PredType::NATIVE_FLOAT, {3},
               std::vector<float>(3, 6e-5f));
    putDataset(f, "/bonds/pair", H5::PredType::NATIVE_INT32, {2, 2}, std::vector<int>{0, 1, 1, 2});
    putDataset(f, "/bonds/radius", H5::PredType::NATIVE_DOUBLE, {2}, std::vector<double>(2, 2e-5));
    putDataset(f, "/bonds/length0", H5::PredType::NATIVE_DOUBLE, {2},
               std::vector<double>{1e-4, 1.4142e-4});
    double vs = 1e-5;
    f.createAttribute("voxel_size", H5::PredType::NATIVE_DOUBLE, H5::DataSpace())
        .write(H5::PredType::NATIVE_DOUBLE, &vs);
    int seed = 42;
    f.createAttribute("seed", H5::PredType::NATIVE_INT, H5::DataSpace())
        .write(H5::PredType::NATIVE_INT, &seed);
    H5::StrType t(H5::PredType::C_S1, 16);
    f.createAttribute("note", t, H5::DataSpace()).write(t, std::string("fixed length"));
  }
  const Structure s = readStructure(p);
  ASSERT_EQ(s.particleCount(), 3u);
  EXPECT_EQ(s.position[3], double(1e-4f));
  EXPECT_EQ(s.pair, (std::vector<std::int64_t>{0, 1, 1, 2}));
  EXPECT_EQ(s.attributes.at("seed"), "42");
  EXPECT_EQ(s.attributes.at("note"), "fixed length");
  EXPECT_EQ(s.voxelSize, 1e-5);
}

// ---------------------------------------------------------------------------------------------
// Failed writes leave nothing behind

std::vector<std::string> listing(const fs::path& d) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(d)) v.push_back(e.path().filename().string());
  std::sort(v.begin(), v.end());
  return v;
}

TEST_F(StructureIo, FailedWritesLeaveNothingBehind) {
  const Structure good = randomStructure(20, 30, false);
  EXPECT_THROW(writeStructure(good, file("missing_folder/s.h5")), InputError);
  EXPECT_FALSE(fs::exists(dir / "missing_folder"));

  fs::create_directory(dir / "s.h5");  // the target is a folder
  EXPECT_THROW(writeStructure(good, file("s.h5")), InputError);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"s.h5"});
  fs::remove(dir / "s.h5");
  fs::create_directory(dir / "t.xdmf");  // the sidecar's name is a folder: write neither file
  EXPECT_THROW(writeStructure(good, file("t.h5")), InputError);
  EXPECT_EQ(listing(dir), std::vector<std::string>{"t.xdmf"});
  fs::remove(dir / "t.xdmf");

  Structure bad = good;
  bad.radius[4] = -1;
  try {
    writeStructure(bad, file("s.h5"));
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/particles/radius[4]"), std::string::npos) << e.what();
  }
  bad = good;
  bad.attributes["voxel_size"] = "1";  // reserved name
  EXPECT_THROW(writeStructure(bad, file("s.h5")), InputError);
  EXPECT_TRUE(listing(dir).empty());
}

TEST_F(StructureIo, ValidateStructureChecksSizes) {
  Structure s = randomStructure(10, 12, true);
  EXPECT_NO_THROW(validateStructure(s, "mem"));
  auto fails = [](Structure t, const std::string& needle) {
    try {
      validateStructure(t, "mem");
      ADD_FAILURE() << "no InputError for " << needle;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Structure t = s;
  t.position.pop_back();
  fails(t, "/particles/position");
  t = s;
  t.externalArea.pop_back();
  fails(t, "/particles/external_area");
  t = s;
  t.bondLength0.push_back(1e-4);
  fails(t, "/bonds/length0");
  t = s;
  t.pair.push_back(1);
  fails(t, "/bonds/pair");
  t = s;
  t.voxelSize = 0;
  fails(t, "voxel_size");
  Structure empty;
  empty.voxelSize = 1e-5;
  fails(empty, "at least one particle");
}

}  // namespace
}  // namespace pbpm
