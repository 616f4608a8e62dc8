// CT volume I/O: round trips through every format and voxel type, raw layouts, TIFF stacks and
// patterns, voxel-size rules, and every bad input (InputError naming the file).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>

#include "common/error.h"
#include "imaging/ct_headers.h"
#include "imaging/ct_io.h"

using namespace pbpm;
namespace fs = std::filesystem;

namespace {

class CtIo : public testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pbpm_ctio_" + std::to_string(::getpid()) + "_" +
                                        testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void writeText(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
  }
  fs::path dir_;
};

template <class T>
Volume<T> sample(int nx, int ny, int nz, double voxel = 12e-6) {
  Volume<T> v;
  v.geom.dims = {nx, ny, nz};
  v.geom.voxel_size = voxel;
  v.geom.origin = {1e-3, -2e-3, 0.5e-3};
  v.data.resize(v.geom.count());
  for (std::size_t i = 0; i < v.data.size(); ++i) {
    if constexpr (std::is_same_v<T, float>) v.data[i] = float(i) * 0.25f - 7.5f;
    else if constexpr (std::is_same_v<T, std::int16_t>) v.data[i] = T(int(i * 37 % 60000) - 30000);
    else v.data[i] = T(i * 2654435761u % (1u << (8 * sizeof(T))));
  }
  return v;
}

// Runs f and checks that it throws InputError whose message contains `needle` (the file name).
void expectInputError(const std::function<void()>& f, const std::string& needle, const std::string& also = "") {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected one naming " << needle;
  } catch (const InputError& e) {
    const std::string m = e.what();
    if (std::getenv("PBPM_SHOW_ERRORS")) std::printf("  message: %s\n", m.c_str());  // to review the wording
    EXPECT_NE(m.find(needle), std::string::npos) << m;
    if (!also.empty()) {
      EXPECT_NE(m.find(also), std::string::npos) << m;
    }
    EXPECT_EQ(m.find("Could not create IO object"), std::string::npos) << m;
  }
}

template <class T>
void expectSame(const Volume<T>& a, const AnyVolume& loaded, bool origin, double relVoxel = 1e-9, double originTol = 1e-12) {
  ASSERT_TRUE(std::holds_alternative<Volume<T>>(loaded)) << voxelTypeName(loaded);
  const auto& b = std::get<Volume<T>>(loaded);
  EXPECT_EQ(a.geom.dims, b.geom.dims);
  EXPECT_NEAR(b.geom.voxel_size, a.geom.voxel_size, relVoxel * a.geom.voxel_size);
  for (int d = 0; d < 3 && origin; ++d) EXPECT_NEAR(b.geom.origin[d], a.geom.origin[d], originTol);
  EXPECT_TRUE(a.data == b.data);
}

TEST_F(CtIo, RoundTripEveryFormatAndType) {
  const AnyVolume vols[] = {sample<std::uint8_t>(9, 7, 5), sample<std::uint16_t>(9, 7, 5),
                            sample<std::int16_t>(9, 7, 5), sample<float>(9, 7, 5)};
  for (const char* ext : {".mha", ".mhd", ".nrrd", ".nii", ".nii.gz", ".tif"})
    for (const auto& v : vols) {
      const std::string f = path("v_" + voxelTypeName(v) + ext);
      SCOPED_TRACE(f);
      writeVolume(v, f);
      const AnyVolume r = loadVolume(f);
      const bool tiff = std::string(ext) == ".tif", nifti = std::string(ext).find(".nii") == 0;
      // TIFF has no origin; NIfTI stores floats (the voxel size is read back as 0.012 mm exactly)
      std::visit([&](const auto& a) { expectSame(a, r, !tiff, 1e-12, nifti ? 1e-9 : 1e-12); }, v);
    }
  // nothing but the outputs is left (temporary names are renamed)
  for (const auto& e : fs::directory_iterator(dir_))
    EXPECT_EQ(e.path().string().find(".tmp-"), std::string::npos) << e.path();
  EXPECT_TRUE(fs::exists(path("v_uint8.raw")));  // the .mhd's data file
}

TEST_F(CtIo, ConvertsOtherTypesToFloat) {
  // int32 and float64 MetaImage written by hand
  std::vector<std::int32_t> i32{-70000, 0, 5, 1 << 20, 7, 8};
  std::vector<double> f64{0.5, -1.25, 3e3, 4, 5, 6};
  writeText("i32.mha", "ObjectType = Image\nNDims = 3\nDimSize = 3 2 1\nElementSpacing = 0.01 0.01 0.01\n"
                       "ElementType = MET_INT\nElementDataFile = LOCAL\n" +
                           std::string(reinterpret_cast<char*>(i32.data()), 24));
  writeText("f64.mha", "ObjectType = Image\nNDims = 3\nDimSize = 3 2 1\nElementSpacing = 0.01 0.01 0.01\n"
                       "ElementType = MET_DOUBLE\nElementDataFile = LOCAL\n" +
                           std::string(reinterpret_cast<char*>(f64.data()), 48));
  const auto a = std::get<Volume<float>>(loadVolume(path("i32.mha")));
  const auto b = std::get<Volume<float>>(loadVolume(path("f64.mha")));
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(a.data[i], float(i32[i]));
    EXPECT_EQ(b.data[i], float(f64[i]));
  }
  EXPECT_DOUBLE_EQ(a.geom.voxel_size, 10e-6);
}

TEST_F(CtIo, RawBothEndiannessesAndHeaderOffset) {
  const auto u16 = sample<std::uint16_t>(6, 5, 4);
  const auto f32 = sample<float>(6, 5, 4);
  const auto u8 = sample<std::uint8_t>(6, 5, 4);
  auto write = [&](const std::string& name, const void* data, std::size_t bytes, int size, bool big, std::size_t header) {
    std::string s(header, 'H');
    const auto* p = static_cast<const char*>(data);
    for (std::size_t i = 0; i < bytes; i += size)
      for (int b = 0; b < size; ++b) s += p[i + (big ? size - 1 - b : b)];
    writeText(name, s);
  };
  write("le.raw", u16.data.data(), u16.data.size() * 2, 2, false, 0);
  write("be.bin", u16.data.data(), u16.data.size() * 2, 2, true, 100);
  write("fbe.vol", f32.data.data(), f32.data.size() * 4, 4, true, 7);
  write("u8.dat", u8.data.data(), u8.data.size(), 1, false, 3);
  LoadOptions o;
  o.voxelSize = 12e-6;
  o.raw = RawSpec{{6, 5, 4}, "uint16", false, 0};
  auto noOrigin = [](auto v) { v.geom.origin = {0, 0, 0}; return v; };
  expectSame(noOrigin(u16), loadVolume(path("le.raw"), o), true);
  o.raw = RawSpec{{6, 5, 4}, "uint16", true, 100};
  expectSame(noOrigin(u16), loadVolume(path("be.bin"), o), true);
  o.raw = RawSpec{{6, 5, 4}, "float32", true, 7};
  expectSame(noOrigin(f32), loadVolume(path("fbe.vol"), o), true);
  o.raw = RawSpec{{6, 5, 4}, "uint8", true, 3};
  expectSame(noOrigin(u8), loadVolume(path("u8.dat"), o), true);
  // int16 is read as signed
  writeText("s.raw", std::string("\xff\xff\x00\x80", 4));
  o.raw = RawSpec{{2, 1, 1}, "int16", false, 0};
  EXPECT_EQ(std::get<Volume<std::int16_t>>(loadVolume(path("s.raw"), o)).data, (std::vector<std::int16_t>{-1, -32768}));
}

TEST_F(CtIo, RawErrorsNameTheFile) {
  writeText("r.raw", std::string(100, '\0'));
  const std::string f = path("r.raw");
  LoadOptions o;
  o.voxelSize = 1e-5;
  o.raw = RawSpec{{10, 10, 1}, "uint16", false, 0};
  expectInputError([&] { loadVolume(f, o); }, f, "truncated");  // needs 200 bytes
  o.raw = RawSpec{{5, 5, 1}, "uint16", false, 0};
  expectInputError([&] { loadVolume(f, o); }, f, "need 50");  // longer than the layout
  o.raw = RawSpec{{10, 0, 1}, "uint8", false, 0};
  expectInputError([&] { loadVolume(f, o); }, f, "> 0");
  o.raw = RawSpec{{10, -10, -1}, "uint8", false, 0};
  expectInputError([&] { loadVolume(f, o); }, f, "> 0");
  o.raw = RawSpec{{10, 10, 1}, "uint32", false, 0};
  expectInputError([&] { loadVolume(f, o); }, f, "uint32");
  o.raw = RawSpec{{10, 10, 1}, "uint8", false, 0};
  o.voxelSize.reset();
  expectInputError([&] { loadVolume(f, o); }, f, "no voxel size; give --voxel-size");
  o.raw = RawSpec{{10, 10, 10}, "uint8", false, 0};  // the missing voxel size is reported first
  expectInputError([&] { loadVolume(f, o); }, f, "no voxel size; give --voxel-size");
  expectInputError([&] { loadVolume(f); }, f, "dimensions and voxel type");  // raw without layout
}

TEST_F(CtIo, TiffFolderSortedNumerically) {
  // slice_1 .. slice_12 without zero padding: a string sort would put 10 before 2
  fs::create_directories(path("stack"));
  const auto v = sample<std::uint16_t>(8, 6, 12, 20e-6);
  for (int k = 0; k < 12; ++k) {
    Volume<std::uint16_t> s{v.geom, {}};
    s.geom.dims[2] = 1;
    s.data.assign(v.data.begin() + k * 48, v.data.begin() + (k + 1) * 48);
    writeVolume(s, path("stack/slice_" + std::to_string(k + 1) + ".tif"));
  }
  writeText("stack/scan.log", "not a slice");
  Progress quiet("test", true);
  auto noOrigin = v;
  noOrigin.geom.origin = {0, 0, 0};
  expectSame(noOrigin, loadVolume(path("stack"), {}, &quiet), true, 1e-12);
  // a sub-range by slice number
  LoadOptions o;
  o.first = 3;
  o.last = 5;
  const auto part = std::get<Volume<std::uint16_t>>(loadVolume(path("stack"), o));
  EXPECT_EQ(part.geom.dims[2], 3);
  EXPECT_EQ(part.data[0], v.data[2 * 48]);
  // a missing slice, then a slice of another size
  fs::remove(path("stack/slice_7.tif"));
  expectInputError([&] { loadVolume(path("stack")); }, path("stack"), "jump from 6 to 8");
  Volume<std::uint16_t> odd{v.geom, std::vector<std::uint16_t>(7 * 6, 1)};
  odd.geom.dims = {7, 6, 1};
  writeVolume(odd, path("stack/slice_7.tif"));
  expectInputError([&] { loadVolume(path("stack")); }, path("stack/slice_7.tif"), "expected 8 x 6");
}

TEST_F(CtIo, TiffPatternAutoRangeAndMissingSlices) {
  fs::create_directories(path("scan"));
  const auto v = sample<std::uint8_t>(5, 4, 7);
  for (int k = 0; k < 7; ++k) {
    Volume<std::uint8_t> s{v.geom, std::vector<std::uint8_t>(v.data.begin() + k * 20, v.data.begin() + (k + 1) * 20)};
    s.geom.dims[2] = 1;
    char name[64];
    std::snprintf(name, sizeof name, "scan/slice_%04d.tif", k + 3);
    writeVolume(s, path(name));
  }
  const std::string pat = path("scan/slice_%04d.tif");
  auto noOrigin = v;
  noOrigin.geom.origin = {0, 0, 0};
  expectSame(noOrigin, loadVolume(pat), true, 1e-12);  // 3..9 detected
  LoadOptions o;
  o.first = 4;
  o.last = 6;
  EXPECT_EQ(geometryOf(loadVolume(pat, o)).dims[2], 3);
  o.last = 12;
  expectInputError([&] { loadVolume(pat, o); }, pat, "slice_0010.tif");  // 10..12 missing
  fs::remove(path("scan/slice_0006.tif"));
  expectInputError([&] { loadVolume(pat); }, pat, "slice_0006.tif");  // gap with slices after it
  o.first = 3;
  o.last = 5;
  EXPECT_EQ(geometryOf(loadVolume(pat, o)).dims[2], 3);
  expectInputError([&] { loadVolume(path("scan/none_%03d.tif")); }, "none_%03d.tif", "no file");
  expectInputError([&] { loadVolume(path("nowhere/slice_%04d.tif")); }, "nowhere", "does not exist");
  expectInputError([&] { loadVolume(path("scan/slice_%s.tif")); }, "slice_%s.tif", "%0Nd");
}

TEST_F(CtIo, MultiPageTiff) {
  const auto v = sample<std::int16_t>(10, 9, 6, 15e-6);
  writeVolume(v, path("stack.tiff"));
  Progress quiet("test", true);
  auto noOrigin = v;
  noOrigin.geom.origin = {0, 0, 0};
  expectSame(noOrigin, loadVolume(path("stack.tiff"), {}, &quiet), true, 1e-12);
}

// A minimal one-page TIFF: w x h voxels of `bits` (8 or 16) per sample, voxel i = (i * 37) % 251
// (+ 1000 for 16 bits), little or big endian, raw or PackBits strips (one strip per row), with
// optional resolution tags and description.
struct TinyTiff {
  int w = 4, h = 3, samples = 1, bits = 8;
  double xres = 0;  // pixels per unit; 0: no resolution tags
  int unit = 0;     // ResolutionUnit; 0: tag absent
  std::string desc;
  bool bigEndian = false, packBits = false;
};
TinyTiff tagged(double xres, int unit, const std::string& desc = "", int samples = 1) {
  TinyTiff t;
  t.xres = xres, t.unit = unit, t.desc = desc, t.samples = samples;
  return t;
}
int tinyValue(int i, int bits) { return (i * 37) % 251 + (bits == 16 ? 1000 : 0); }

std::string tiny(const TinyTiff& t) {
  auto bytes = [&](std::uint64_t v, int n) {
    std::string b(n, '\0');
    for (int i = 0; i < n; ++i) b[t.bigEndian ? n - 1 - i : i] = char(v >> (8 * i));
    return b;
  };
  // pixel rows, each its own strip
  std::vector<std::string> rows(t.h);
  for (int y = 0; y < t.h; ++y)
    for (int x = 0; x < t.w * t.samples; ++x) rows[y] += bytes(tinyValue(y * t.w * t.samples + x, t.bits), t.bits / 8);
  if (t.packBits)  // one literal run per row (rows are short): header byte n-1, then n bytes
    for (auto& r : rows) r = char(r.size() - 1) + r;
  struct E { std::uint16_t tag, type; std::uint32_t n; std::string value; };  // value: inline or out of line
  std::vector<E> e;
  std::string offsets, counts;
  for (const auto& r : rows) counts += bytes(r.size(), 4);
  auto shortTag = [&](std::uint16_t tag, std::uint32_t v) { e.push_back({tag, 3, 1, bytes(v, 2) + bytes(0, 2)}); };
  auto rational = [&](double r) { return bytes(std::uint64_t(std::llround(r * 1000)), 4) + bytes(1000, 4); };
  shortTag(256, t.w);
  shortTag(257, t.h);
  if (t.samples == 1) shortTag(258, t.bits);
  else e.push_back({258, 3, std::uint32_t(t.samples), bytes(t.bits, 2) + bytes(t.bits, 2) + bytes(t.bits, 2)});
  shortTag(259, t.packBits ? 32773 : 1);
  shortTag(262, t.samples == 1 ? 1 : 2);
  if (!t.desc.empty()) e.push_back({270, 2, std::uint32_t(t.desc.size() + 1), t.desc + '\0'});
  e.push_back({273, 4, std::uint32_t(t.h), ""});  // filled in below
  shortTag(277, t.samples);
  shortTag(278, 1);
  e.push_back({279, 4, std::uint32_t(t.h), counts});
  if (t.xres > 0) e.push_back({282, 5, 1, rational(t.xres)}), e.push_back({283, 5, 1, rational(t.xres)});
  if (t.unit) shortTag(296, t.unit);
  // layout: header, IFD, out-of-line values, strips
  const std::uint32_t ifdEnd = 8 + 2 + std::uint32_t(e.size()) * 12 + 4;
  std::uint32_t extraSize = 0;
  for (const auto& x : e) extraSize += x.tag == 273 ? 4 * t.h : (x.value.size() > 4 ? std::uint32_t(x.value.size()) : 0);
  std::uint32_t strip = ifdEnd + extraSize;
  for (const auto& r : rows) offsets += bytes(strip, 4), strip += std::uint32_t(r.size());
  std::string out = (t.bigEndian ? "MM" : "II") + bytes(42, 2) + bytes(8, 4) + bytes(e.size(), 2), extra;
  for (auto& x : e) {
    if (x.tag == 273) x.value = offsets;
    out += bytes(x.tag, 2) + bytes(x.type, 2) + bytes(x.n, 4);
    if (x.value.size() <= 4) {
      out += x.value + std::string(4 - x.value.size(), '\0');
    } else {
      out += bytes(ifdEnd + extra.size(), 4);
      extra += x.value;
    }
  }
  out += bytes(0, 4) + extra;
  for (const auto& r : rows) out += r;
  return out;
}

TEST_F(CtIo, TiffByteOrderBitsAndCompression) {
  // little/big endian, 8/16 bit, raw (copied strip by strip) or PackBits (decoded by libtiff)
  for (bool big : {false, true})
    for (int bits : {8, 16})
      for (bool pack : {false, true}) {
        TinyTiff t;
        t.w = 5, t.h = 4, t.bits = bits, t.bigEndian = big, t.packBits = pack, t.xres = 1000, t.unit = 3;
        writeText("t.tif", tiny(t));
        const AnyVolume v = loadVolume(path("t.tif"));
        SCOPED_TRACE(testing::Message() << "big=" << big << " bits=" << bits << " packbits=" << pack);
        EXPECT_EQ(geometryOf(v).dims, (std::array<int, 3>{5, 4, 1}));
        std::visit([&](const auto& x) {
          ASSERT_EQ(x.data.size(), 20u);
          for (int i = 0; i < 20; ++i) EXPECT_EQ(int(x.data[i]), tinyValue(i, bits)) << i;
        }, v);
      }
}

TEST_F(CtIo, TiffVoxelSizeFromTags) {
  auto vs = [&](const std::string& name, const LoadOptions& o = {}) { return geometryOf(loadVolume(path(name), o)).voxel_size; };
  writeText("cm.tif", tiny(tagged(1000, 3)));  // 1000 px/cm = 10 um
  EXPECT_NEAR(vs("cm.tif"), 10e-6, 1e-12);
  writeText("inch.tif", tiny(tagged(2540, 2)));  // 2540 dpi = 10 um
  EXPECT_NEAR(vs("inch.tif"), 10e-6, 1e-12);
  writeText("ij.tif", tiny(tagged(0.08, 1, "ImageJ=1.53t\nunit=micron\nspacing=12.5\n")));  // 12.5 um
  EXPECT_NEAR(vs("ij.tif"), 12.5e-6, 1e-12);
  writeText("ijaniso.tif", tiny(tagged(0.08, 1, "ImageJ=1.53t\nunit=micron\nspacing=25\n")));
  expectInputError([&] { vs("ijaniso.tif"); }, path("ijaniso.tif"), "anisotropic");
  for (const char* f : {"none.tif", "dpi72.tif", "nounit.tif"}) {
    writeText("none.tif", tiny(tagged(0.08, 0)));
    writeText("dpi72.tif", tiny(tagged(72, 2)));  // a writer's default, not a calibration
    writeText("nounit.tif", tiny(tagged(1000, 1)));
    expectInputError([&] { vs(f); }, path(f), "no voxel size in the header; give --voxel-size");
    LoadOptions o;
    o.voxelSize = 12e-6;
    EXPECT_DOUBLE_EQ(vs(f, o), 12e-6);
  }
  writeText("rgb.tif", tiny(tagged(1000, 3, "", 3)));
  expectInputError([&] { vs("rgb.tif"); }, path("rgb.tif"), "components");
}

// A NIfTI-1 header (4 x 3 x 2 voxels, datatype 2 = uint8 or 512 = uint16) in either byte order.
std::string niftiHeader(char units, float pix, std::int16_t datatype, bool big) {
  std::string h(352, '\0');
  auto put = [&](std::size_t off, auto v) {
    char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    if (big) std::reverse(b, b + sizeof v);
    std::memcpy(&h[off], b, sizeof v);
  };
  put(0, std::int32_t(348));
  const std::int16_t dim[8] = {3, 4, 3, 2, 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put(40 + 2 * i, dim[i]);
  put(70, datatype);
  put(72, std::int16_t(datatype == 2 ? 8 : 16));
  const float pixdim[8] = {1, pix, pix, pix, 0, 0, 0, 0};
  for (int i = 0; i < 8; ++i) put(76 + 4 * i, pixdim[i]);
  put(108, 352.0f);
  put(112, 1.0f);
  h[123] = units;
  std::memcpy(&h[344], "n+1", 4);
  return h;
}

TEST_F(CtIo, NiftiBigEndian) {
  std::string data;
  for (int i = 0; i < 24; ++i) data += char(i), data += char(0x10);  // big-endian i*256 + 16
  writeText("be.nii", niftiHeader(2, 0.015f, 512, true) + data);
  const auto v = std::get<Volume<std::uint16_t>>(loadVolume(path("be.nii")));
  for (int i = 0; i < 24; ++i) EXPECT_EQ(v.data[i], i * 256 + 16);
  EXPECT_NEAR(v.geom.voxel_size, 15e-6, 1e-15);  // 0.015f read back as 0.015
}

TEST_F(CtIo, HeaderVoxelSizeRules) {
  const std::string px(24, '\x05');
  const std::string mhaBase = "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\n";
  writeText("nosp.mha", mhaBase + "ElementDataFile = LOCAL\n" + px);
  writeText("aniso.mha", mhaBase + "ElementSpacing = 0.012 0.012 0.024\nElementDataFile = LOCAL\n" + px);
  writeText("mm.mha", mhaBase + "ElementSpacing = 0.012 0.012 0.012\nElementDataFile = LOCAL\n" + px);
  LoadOptions flag;
  flag.voxelSize = 20e-6;
  expectInputError([&] { loadVolume(path("nosp.mha")); }, path("nosp.mha"), "no voxel size in the header; give --voxel-size");
  EXPECT_DOUBLE_EQ(geometryOf(loadVolume(path("nosp.mha"), flag)).voxel_size, 20e-6);
  expectInputError([&] { loadVolume(path("aniso.mha")); }, path("aniso.mha"), "anisotropic");
  EXPECT_DOUBLE_EQ(geometryOf(loadVolume(path("aniso.mha"), flag)).voxel_size, 20e-6);
  EXPECT_NEAR(geometryOf(loadVolume(path("mm.mha"))).voxel_size, 12e-6, 1e-15);     // header in mm
  EXPECT_DOUBLE_EQ(geometryOf(loadVolume(path("mm.mha"), flag)).voxel_size, 20e-6);  // flag wins

  const std::string nrrdBase = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n";
  writeText("nosp.nrrd", nrrdBase + "\n" + px);
  writeText("sp.nrrd", nrrdBase + "spacings: 0.012 0.012 0.012\n\n" + px);
  writeText("um.nrrd", nrrdBase + "space: 3D-right-handed\nspace directions: (12,0,0) (0,12,0) (0,0,12)\n"
                                  "space units: \"um\" \"um\" \"um\"\n\n" + px);
  writeText("bad.nrrd", nrrdBase + "spacings: 1 1 1\nunits: \"furlong\" \"furlong\" \"furlong\"\n\n" + px);
  expectInputError([&] { loadVolume(path("nosp.nrrd")); }, path("nosp.nrrd"), "no voxel size");
  EXPECT_NEAR(geometryOf(loadVolume(path("sp.nrrd"))).voxel_size, 12e-6, 1e-15);
  EXPECT_NEAR(geometryOf(loadVolume(path("um.nrrd"))).voxel_size, 12e-6, 1e-15);
  expectInputError([&] { loadVolume(path("bad.nrrd")); }, path("bad.nrrd"), "furlong");
  // detached header: the data file is relative to the header's folder
  writeText("d.nhdr", nrrdBase + "spacings: 0.01 0.01 0.01\ndata file: d.dat\n");
  writeText("d.dat", px);
  EXPECT_NEAR(geometryOf(loadVolume(path("d.nhdr"))).voxel_size, 10e-6, 1e-15);
  writeText("d.dat", px.substr(3));
  expectInputError([&] { loadVolume(path("d.nhdr")); }, path("d.dat"), "expects 24");

  // NIfTI: pixdim counts only with a spatial unit in xyzt_units
  auto nifti = [&](const std::string& name, char units, float pix) { writeText(name, niftiHeader(units, pix, 2, false) + px); };
  nifti("u0.nii", 0, 12);
  nifti("um.nii", 3, 12);
  nifti("m.nii", 1, 12e-6f);
  expectInputError([&] { loadVolume(path("u0.nii")); }, path("u0.nii"), "no voxel size");
  EXPECT_NEAR(geometryOf(loadVolume(path("um.nii"))).voxel_size, 12e-6, 1e-11);
  EXPECT_NEAR(geometryOf(loadVolume(path("m.nii"))).voxel_size, 12e-6, 1e-11);
  EXPECT_DOUBLE_EQ(geometryOf(loadVolume(path("u0.nii"), flag)).voxel_size, 20e-6);
  flag.voxelSize = -1;
  expectInputError([&] { loadVolume(path("mm.mha"), flag); }, path("mm.mha"), "> 0");
}

TEST_F(CtIo, BadInputsNameTheFile) {
  const auto v = sample<std::uint16_t>(8, 8, 8);
  expectInputError([&] { loadVolume(path("missing.mha")); }, path("missing.mha"), "does not exist");
  fs::create_directories(path("empty"));
  expectInputError([&] { loadVolume(path("empty")); }, path("empty"), "no .tif");
  writeText("x.xyz", "hello");
  expectInputError([&] { loadVolume(path("x.xyz")); }, path("x.xyz"), "unknown format");
  for (const char* f : {"junk.mha", "junk.nrrd", "junk.nii", "junk.tif", "junk.nii.gz"}) {
    writeText(f, "this is not an image at all, just text\n");
    expectInputError([&] { loadVolume(path(f)); }, path(f));
  }
  // truncated data: MetaImage (local and .mhd/.raw), NRRD, NIfTI, multi-page TIFF
  for (const char* f : {"t.mha", "t.nrrd", "t.nii", "t.tif", "t.mhd", "t.nii.gz"}) {
    writeVolume(v, path(f));
    const std::string data = std::string(f) == "t.mhd" ? path("t.raw") : path(f);
    fs::resize_file(data, fs::file_size(data) - 300);
    expectInputError([&] { loadVolume(path(f)); }, std::string(f) == "t.mhd" ? "t.raw" : path(f));
  }
  // zero dimension, colour image, 4-D image
  writeText("zero.mha", "ObjectType = Image\nNDims = 3\nDimSize = 0 4 4\nElementSpacing = 1 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n");
  expectInputError([&] { loadVolume(path("zero.mha")); }, path("zero.mha"));
  writeText("rgb.mha", "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementSpacing = 1 1 1\nElementNumberOfChannels = 3\n"
                       "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + std::string(24, 'a'));
  expectInputError([&] { loadVolume(path("rgb.mha")); }, path("rgb.mha"), "components");
  writeText("4d.mha", "ObjectType = Image\nNDims = 4\nDimSize = 2 2 2 2\nElementSpacing = 1 1 1 1\n"
                      "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + std::string(16, 'a'));
  expectInputError([&] { loadVolume(path("4d.mha")); }, path("4d.mha"), "4-D");
  // non-finite voxels: count and first index
  auto f = sample<float>(6, 5, 4);
  f.data[f.geom.index(2, 3, 1)] = std::nanf("");
  f.data[f.geom.index(4, 4, 3)] = INFINITY;
  writeVolume(f, path("nan.mha"));
  expectInputError([&] { loadVolume(path("nan.mha")); }, path("nan.mha"), "2 voxels are NaN or infinite (the first at voxel (2, 3, 1))");
  // a slice range for a single file
  LoadOptions o;
  o.first = 2;
  writeVolume(v, path("ok.mha"));
  expectInputError([&] { loadVolume(path("ok.mha"), o); }, path("ok.mha"), "slice range");
}

// MetaImage headers ITK's reader misreads: compressed, HeaderSize and data-file names with spaces
// read correctly when complete and are refused when short (ITK zero-fills them with no error);
// NDims = -3 (on which ITK's reader never returns) and a DimSize of the wrong length are refused
// from the header alone.
TEST_F(CtIo, MetaImageVariantsReadOrAreRefused) {
  const auto v = sample<std::uint16_t>(6, 5, 4);
  const std::size_t bytes = v.data.size() * 2;
  const std::string head = "ObjectType = Image\nNDims = 3\nDimSize = 6 5 4\nElementSpacing = 0.012 0.012 0.012\n"
                           "ElementType = MET_USHORT\n";
  const std::string raw(reinterpret_cast<const char*>(v.data.data()), bytes);
  auto zip = [](const std::string& in) {
    uLongf n = compressBound(uLong(in.size()));
    std::string out(n, '\0');
    compress(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(in.data()), uLong(in.size()));
    out.resize(n);
    return out;
  };
  // compressed, little- and big-endian
  writeText("z.mha", head + "CompressedData = True\nElementDataFile = LOCAL\n" + zip(raw));
  expectSame(v, loadVolume(path("z.mha")), false, 1e-9);
  std::string swapped = raw;
  for (std::size_t k = 0; k + 1 < swapped.size(); k += 2) std::swap(swapped[k], swapped[k + 1]);
  writeText("zb.mha", head + "BinaryDataByteOrderMSB = True\nCompressedData = True\nElementDataFile = LOCAL\n" + zip(swapped));
  expectSame(v, loadVolume(path("zb.mha")), false, 1e-9);
  const std::string shortZip = zip(raw.substr(0, bytes - 40));
  writeText("zs.mha", head + "CompressedData = True\nElementDataFile = LOCAL\n" + shortZip);
  expectInputError([&] { loadVolume(path("zs.mha")); }, path("zs.mha"), "inflates to " + std::to_string(bytes - 40));
  // a compressed stream that cannot hold what the header claims (1032:1 is deflate's limit): refused
  // before the 8 GB are allocated
  writeText("zbig.mha", "ObjectType = Image\nNDims = 3\nDimSize = 2000 2000 2000\nElementSpacing = 0.012 0.012 0.012\n"
                        "ElementType = MET_UCHAR\nCompressedData = True\nElementDataFile = LOCAL\n" + zip(std::string(1000, 'a')));
  expectInputError([&] { loadVolume(path("zbig.mha")); }, path("zbig.mha"), "inflate to at most");
  // HeaderSize, a data file with a space in its name
  writeText("my data.raw", std::string(16, 'x') + raw);
  writeText("hs.mhd", head + "HeaderSize = 16\nElementDataFile = my data.raw\n");
  expectSame(v, loadVolume(path("hs.mhd")), false, 1e-9);
  writeText("short data.raw", std::string(16, 'x') + raw.substr(0, bytes - 2));
  writeText("hs-short.mhd", head + "HeaderSize = 16\nElementDataFile = short data.raw\n");
  expectInputError([&] { loadVolume(path("hs-short.mhd")); }, path("short data.raw"), "expects " + std::to_string(bytes));
  writeText("end.mhd", head + "HeaderSize = -1\nElementDataFile = my data.raw\n");
  expectSame(v, loadVolume(path("end.mhd")), false, 1e-9);
  // headers ITK would hang on or misread
  writeText("nd.mha", "ObjectType = Image\nNDims = -3\nDimSize = 8 8 8\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" +
                          std::string(512, 'a'));
  expectInputError([&] { loadVolume(path("nd.mha")); }, path("nd.mha"), "NDims = -3");
  writeText("dims.mha", "ObjectType = Image\nNDims = 3\nDimSize = 8 8\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" +
                            std::string(512, 'a'));
  expectInputError([&] { loadVolume(path("dims.mha")); }, path("dims.mha"), "DimSize = 8 8");
}

// Inputs that are not regular files (a FIFO would block the read forever, a symlink loop threw a
// filesystem error: exit 1), NIfTI pixdim that is not a voxel size (ITK turns NaN into 1 mm) and a
// NIfTI header claiming more voxels than its file holds (refused before the allocation).
TEST_F(CtIo, FifosLoopsNanPixdimAndLyingNiftiHeaders) {
  ASSERT_EQ(::mkfifo(path("f.mha").c_str(), 0600), 0);
  expectInputError([&] { loadVolume(path("f.mha")); }, path("f.mha"), "not a regular file");
  fs::create_symlink(path("b.mha"), path("a.mha"));
  fs::create_symlink(path("a.mha"), path("b.mha"));
  expectInputError([&] { loadVolume(path("a.mha")); }, path("a.mha"), "cannot be read");
  const auto v = sample<std::uint8_t>(4, 4, 4);
  for (const char* f : {"p.nii", "p.nii.gz"}) {
    writeVolume(v, path(f));
    expectSame(v, loadVolume(path(f)), false, 1e-6);
  }
  // pixdim[1] = NaN at byte 80 of the (uncompressed) NIfTI-1 header
  std::string nii;
  {
    std::ifstream in(path("p.nii"), std::ios::binary);
    nii.assign(std::istreambuf_iterator<char>(in), {});
  }
  const float nan = std::nanf("");
  std::string bad = nii;
  std::memcpy(bad.data() + 80, &nan, 4);
  writeText("nan.nii", bad);
  expectInputError([&] { loadVolume(path("nan.nii")); }, path("nan.nii"), "NIfTI pixdim 'nan");
  LoadOptions o;
  o.voxelSize = 12e-6;
  EXPECT_EQ(std::get<Volume<std::uint8_t>>(loadVolume(path("nan.nii"), o)).geom.voxel_size, 12e-6);
  // dims 1200^3 (1.7 GB) in a file of a few hundred bytes
  std::string huge = nii;
  for (int d = 0; d < 3; ++d) {
    const std::int16_t n = 1200;
    std::memcpy(huge.data() + 42 + 2 * d, &n, 2);
  }
  writeText("huge.nii", huge);
  expectInputError([&] { loadVolume(path("huge.nii")); }, path("huge.nii"), "expects 1728000000");
  // the memory bound itself: refused with the estimate
  expectInputError([&] { ctio::requireFitsInMemory("big.raw", {100000, 100000, 100000}, 2); }, "big.raw", "need 2e+06 GB");  // 1e15 voxels x 2 bytes
}

TEST_F(CtIo, WriteErrors) {
  const AnyVolume v = sample<std::uint8_t>(4, 4, 4);
  expectInputError([&] { writeVolume(v, path("out.vdb")); }, path("out.vdb"), "unknown output format");
  expectInputError([&] { writeVolume(v, path("no/such/dir/out.mha")); }, "no/such/dir", "does not exist");
}

TEST(CtIoParseLength, UnitsAndGarbage) {
  EXPECT_DOUBLE_EQ(parseLength("12um"), 12e-6);
  EXPECT_DOUBLE_EQ(parseLength("12e-6"), 12e-6);
  EXPECT_DOUBLE_EQ(parseLength("0.012mm"), 12e-6);
  EXPECT_DOUBLE_EQ(parseLength("12 \xc2\xb5m"), 12e-6);  // micro sign
  EXPECT_DOUBLE_EQ(parseLength("12\xce\xbcm"), 12e-6);   // Greek mu
  EXPECT_DOUBLE_EQ(parseLength(" 12 micron "), 12e-6);
  EXPECT_DOUBLE_EQ(parseLength("1.2cm"), 0.012);
  EXPECT_DOUBLE_EQ(parseLength("+3 m"), 3.0);
  EXPECT_DOUBLE_EQ(parseLength("500nm"), 500e-9);
  for (const char* bad : {"", "abc", "um", "12 furlong", "12umm", "nan", "NaN um", "inf", "1e999", "-1um", "0", "0mm",
                          "12,5um", "12um 3"}) {
    try {
      parseLength(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("'" + std::string(bad) + "'"), std::string::npos) << e.what();
    }
  }
  try {
    parseLength("5 furlong", "--probe-diameter");
    ADD_FAILURE() << "accepted furlongs";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--probe-diameter '5 furlong'", 0), 0u) << e.what();
  }
}

}  // namespace
