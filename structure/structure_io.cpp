#include "structure/structure_io.h"

#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <optional>
#include <set>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/memory.h"
#include "structure/hdf5_handle.h"
#include "structure/xdmf.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFormat = "pelletbpm-structure";
constexpr const char* kUnits = "SI (m, m^2)";
const std::set<std::string> kReservedAttributes = {"units", "voxel_size", "format",
                                                   "format_version"};
// Arrays above this many elements are chunked and compressed; smaller ones stay contiguous, where
// filter overhead would outweigh the saving.
constexpr hsize_t kCompressAbove = 65536;
constexpr hsize_t kChunkElements =
    65536;  // 512 KiB of float64: fits HDF5's default 1 MiB chunk cache
constexpr unsigned kDeflateLevel = 4;

std::string num(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back bit-exact
  return std::string(buf, r.ptr);
}

// ---------------------------------------------------------------------------------------------
// Validation

template <class Pred>
void checkEach(const std::vector<double>& v, const std::string& where, const char* dataset, Pred ok,
               const char* expected) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!ok(v[i]))
      throw InputError(where + ": " + dataset + "[" + std::to_string(i) + "] is " + num(v[i]) +
                       "; expected " + expected);
}

void checkSize(std::size_t got, std::size_t want, const std::string& where, const char* what,
               const std::string& expected) {
  if (got != want)
    throw InputError(where + ": " + what + " has " + std::to_string(got) + " values; expected " +
                     std::to_string(want) + " (" + expected + ")");
}

using h5::Hid;
using h5::hdf5Error;
using h5::silenceHdf5;

// Writing: an HDF5 failure is an output that cannot be written (disk full, quota, I/O error): exit
// code 2 with the path and the system's reason.
hid_t wcheck(hid_t r, const std::string& where, const std::string& what) {
  if (r < 0) throw OutputError(where + ": HDF5 failed to " + what + " (" + hdf5Error() + ")");
  return r;
}

Hid stringType(H5T_cset_t cset) {
  Hid t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), cset);
  return t;
}

void writeStringAttribute(hid_t obj, const std::string& name, const std::string& value,
                          const std::string& where) {
  // Variable-length UTF-8: h5py reads it as str, ParaView and h5dump show it as text.
  Hid type = stringType(H5T_CSET_UTF8);
  Hid space(wcheck(H5Screate(H5S_SCALAR), where, "create a dataspace"), H5Sclose);
  Hid attr(wcheck(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                  where, "create attribute '" + name + "'"),
           H5Aclose);
  const char* p = value.c_str();
  wcheck(H5Awrite(attr.get(), type.get(), &p), where, "write attribute '" + name + "'");
}

void writeScalarAttribute(hid_t obj, const char* name, hid_t fileType, hid_t memType, const void* v,
                          const std::string& where) {
  Hid space(wcheck(H5Screate(H5S_SCALAR), where, "create a dataspace"), H5Sclose);
  Hid attr(wcheck(H5Acreate2(obj, name, fileType, space.get(), H5P_DEFAULT, H5P_DEFAULT), where,
                  std::string("create attribute '") + name + "'"),
           H5Aclose);
  wcheck(H5Awrite(attr.get(), memType, v), where, std::string("write attribute '") + name + "'");
}

Hid createGroup(hid_t file, const char* name, const std::string& where) {
  Hid gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
  wcheck(H5Pset_obj_track_times(gcpl.get(), false), where, "set group properties");
  return Hid(wcheck(H5Gcreate2(file, name, H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), where,
                    std::string("create group ") + name),
             H5Gclose);
}

// Writes rows x cols (cols = 0: a 1-D array of rows) elements from `data`.
void writeDataset(hid_t group, const char* name, const char* path, hid_t fileType, hid_t memType,
                  const void* data, hsize_t rows, hsize_t cols, const char* units,
                  const std::string& where) {
  const int rank = cols ? 2 : 1;
  const hsize_t dims[2] = {rows, cols};
  const hsize_t total = rows * std::max<hsize_t>(cols, 1);
  Hid space(wcheck(H5Screate_simple(rank, dims, nullptr), where, "create a dataspace"), H5Sclose);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  wcheck(H5Pset_obj_track_times(dcpl.get(), false), where, "set dataset properties");
  if (total > kCompressAbove) {
    const hsize_t chunk[2] = {
        std::min(rows, std::max<hsize_t>(1, kChunkElements / std::max<hsize_t>(cols, 1))), cols};
    wcheck(H5Pset_chunk(dcpl.get(), rank, chunk), where, "set chunking");
    // Shuffle groups the bytes of equal significance: the high bytes of indices and the
    // exponents of radii and lengths are nearly constant, so deflate then compresses them well.
    wcheck(H5Pset_shuffle(dcpl.get()), where, "set the shuffle filter");
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0)
      wcheck(H5Pset_deflate(dcpl.get(), kDeflateLevel), where, "set the deflate filter");
  }
  Hid dset(
      wcheck(H5Dcreate2(group, name, fileType, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
             where, std::string("create dataset ") + path),
      H5Dclose);
  if (total > 0)
    wcheck(H5Dwrite(dset.get(), memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), where,
           std::string("write dataset ") + path);
  writeStringAttribute(dset.get(), "units", units, where);
}

void writeHdf5(const Structure& s, const fs::path& tmp, const std::string& where) {
  // Timestamps in object headers would make two writes of the same structure differ.
  Hid fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  wcheck(H5Pset_obj_track_times(fcpl.get(), false), where, "set file properties");
  Hid file(wcheck(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), where,
                  "create '" + tmp.string() + "'"),
           H5Fclose);
  const hid_t root = file.get();
  writeStringAttribute(root, "units", kUnits, where);
  writeScalarAttribute(root, "voxel_size", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &s.voxelSize, where);
  writeStringAttribute(root, "format", kFormat, where);
  const std::int64_t version = kStructureFormatVersion;
  writeScalarAttribute(root, "format_version", H5T_STD_I64LE, H5T_NATIVE_INT64, &version, where);
  for (const auto& [key, value] : s.attributes) writeStringAttribute(root, key, value, where);

  const hsize_t n = s.particleCount(), m = s.bondCount();
  {
    Hid g = createGroup(root, "particles", where);
    writeDataset(g.get(), "position", "/particles/position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                 s.position.data(), n, 3, "m", where);
    writeDataset(g.get(), "radius", "/particles/radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                 s.radius.data(), n, 0, "m", where);
    if (!s.externalArea.empty())
      writeDataset(g.get(), "external_area", "/particles/external_area", H5T_IEEE_F64LE,
                   H5T_NATIVE_DOUBLE, s.externalArea.data(), n, 0, "m^2", where);
  }
  {
    Hid g = createGroup(root, "bonds", where);
    writeDataset(g.get(), "pair", "/bonds/pair", H5T_STD_I64LE, H5T_NATIVE_INT64, s.pair.data(), m,
                 2, "1", where);
    writeDataset(g.get(), "radius", "/bonds/radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                 s.bondRadius.data(), m, 0, "m", where);
    writeDataset(g.get(), "length0", "/bonds/length0", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                 s.bondLength0.data(), m, 0, "m", where);
  }
  {
    std::vector<std::int64_t> vertex(n);
    std::iota(vertex.begin(), vertex.end(), std::int64_t{0});
    Hid g = createGroup(root, "xdmf", where);
    writeDataset(g.get(), "polyvertex", "/xdmf/polyvertex", H5T_STD_I64LE, H5T_NATIVE_INT64,
                 vertex.data(), n, 0, "1", where);
  }
  wcheck(file.close(), where, "close (flush) '" + tmp.string() + "'");
}

// ---------------------------------------------------------------------------------------------
// Reading: everything wrong with the file is the user's input (exit code 2).

hid_t rcheck(hid_t r, const std::string& file, const std::string& what) {
  if (r < 0) throw InputError(file + ": cannot " + what + " (" + hdf5Error() + ")");
  return r;
}

bool isScalarOrSingle(hid_t space) {
  return H5Sget_simple_extent_type(space) != H5S_NULL && H5Sget_simple_extent_npoints(space) == 1;
}

// A string attribute of either storage (variable or fixed length); nullopt when absent.
std::optional<std::string> readStringAttribute(hid_t obj, const std::string& name,
                                               const std::string& file, const std::string& owner) {
  if (H5Aexists(obj, name.c_str()) <= 0) return std::nullopt;
  const std::string label = "attribute '" + name + "' of " + owner;
  Hid attr(rcheck(H5Aopen(obj, name.c_str(), H5P_DEFAULT), file, "open " + label), H5Aclose);
  Hid type(rcheck(H5Aget_type(attr.get()), file, "read the type of " + label), H5Tclose);
  Hid space(rcheck(H5Aget_space(attr.get()), file, "read the shape of " + label), H5Sclose);
  if (H5Tget_class(type.get()) != H5T_STRING || !isScalarOrSingle(space.get()))
    throw InputError(file + ": " + label + " is not a single string; expected text");
  if (H5Tis_variable_str(type.get()) > 0) {
    Hid mem = stringType(H5Tget_cset(type.get()));
    char* p = nullptr;
    rcheck(H5Aread(attr.get(), mem.get(), &p), file, "read " + label);
    std::string value = p ? p : "";
    H5free_memory(p);
    return value;
  }
  std::string buf(H5Tget_size(type.get()), '\0');
  rcheck(H5Aread(attr.get(), type.get(), buf.data()), file, "read " + label);
  buf.resize(std::min(buf.find('\0'), buf.size()));
  if (H5Tget_strpad(type.get()) == H5T_STR_SPACEPAD) buf.erase(buf.find_last_not_of(' ') + 1);
  return buf;
}

// A numeric scalar attribute as double (float class) or int64 (integer class); nullopt if absent.
struct Number {
  H5T_class_t cls;
  double f = 0;
  std::int64_t i = 0;
};
std::optional<Number> readNumberAttribute(hid_t obj, const std::string& name,
                                          const std::string& file, const std::string& expected) {
  if (H5Aexists(obj, name.c_str()) <= 0) return std::nullopt;
  const std::string label = "root attribute '" + name + "'";
  Hid attr(rcheck(H5Aopen(obj, name.c_str(), H5P_DEFAULT), file, "open " + label), H5Aclose);
  Hid type(rcheck(H5Aget_type(attr.get()), file, "read the type of " + label), H5Tclose);
  Hid space(rcheck(H5Aget_space(attr.get()), file, "read the shape of " + label), H5Sclose);
  Number v{H5Tget_class(type.get())};
  if (!isScalarOrSingle(space.get()) || (v.cls != H5T_FLOAT && v.cls != H5T_INTEGER))
    throw InputError(file + ": " + label + " is not a single number; expected " + expected);
  if (v.cls == H5T_FLOAT)
    rcheck(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &v.f), file, "read " + label);
  else
    rcheck(H5Aread(attr.get(), H5T_NATIVE_INT64, &v.i), file, "read " + label);
  return v;
}

struct ArraySpec {
  const char* path;     // "/particles/radius"
  H5T_class_t cls;      // H5T_FLOAT or H5T_INTEGER
  hsize_t cols;         // 0: 1-D; else rows x cols
  const char* units;    // expected "units" attribute, when the file has one
  const char* meaning;  // for messages: "particle radii in m"
};

// Opens, checks type class, rank and column count; returns the row count.
Hid openArray(hid_t file, const ArraySpec& a, const std::string& fname, hsize_t& rows) {
  const std::string p = a.path;
  const std::string group = p.substr(0, p.rfind('/'));
  const std::string rankText = a.cols ? "rows x " + std::to_string(a.cols) : "a 1-D array";
  const std::string expected = std::string(a.cls == H5T_FLOAT ? "float" : "integer") + " " +
                               rankText + " (" + a.meaning + ")";
  if (H5Lexists(file, group.c_str(), H5P_DEFAULT) <= 0 || H5Lexists(file, a.path, H5P_DEFAULT) <= 0)
    throw InputError(fname + ": dataset " + p + " is missing; expected " + expected);
  Hid obj(rcheck(H5Oopen(file, a.path, H5P_DEFAULT), fname, "open " + p), H5Oclose);
  if (H5Iget_type(obj.get()) != H5I_DATASET)
    throw InputError(fname + ": " + p + " is not a dataset; expected " + expected);
  Hid dset(rcheck(H5Dopen2(file, a.path, H5P_DEFAULT), fname, "open dataset " + p), H5Dclose);
  Hid type(rcheck(H5Dget_type(dset.get()), fname, "read the type of " + p), H5Tclose);
  if (H5Tget_class(type.get()) != a.cls)
    throw InputError(fname + ": dataset " + p + " has the wrong type class (" +
                     (H5Tget_class(type.get()) == H5T_FLOAT     ? "float"
                      : H5Tget_class(type.get()) == H5T_INTEGER ? "integer"
                                                                : "neither integer nor float") +
                     "); expected " + expected);
  Hid space(rcheck(H5Dget_space(dset.get()), fname, "read the shape of " + p), H5Sclose);
  const int rank = H5Sget_simple_extent_type(space.get()) == H5S_SIMPLE
                       ? H5Sget_simple_extent_ndims(space.get())
                       : 0;
  hsize_t dims[H5S_MAX_RANK] = {};
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  std::string shape = rank == 0 ? "scalar" : std::to_string(dims[0]);
  for (int d = 1; d < rank; ++d) shape += " x " + std::to_string(dims[d]);
  if (rank != (a.cols ? 2 : 1) || (a.cols && dims[1] != a.cols))
    throw InputError(fname + ": dataset " + p + " has shape " + shape + "; expected " + expected);
  if (auto u = readStringAttribute(dset.get(), "units", fname, p); u && *u != a.units)
    throw InputError(fname + ": dataset " + p + " has units '" + *u + "'; expected '" + a.units +
                     "'");
  rows = dims[0];
  return dset;
}

template <class T>
std::vector<T> readArray(hid_t file, const ArraySpec& a, const std::string& fname, hsize_t& rows,
                         std::optional<hsize_t> wantRows, const char* wantWhat) {
  Hid dset = openArray(file, a, fname, rows);
  if (wantRows && rows != *wantRows)
    throw InputError(fname + ": dataset " + a.path + " has " + std::to_string(rows) +
                     " rows; expected " + std::to_string(*wantRows) + " (" + wantWhat + ")");
  requireFitsInMemory(double(rows) * double(std::max<hsize_t>(a.cols, 1)) * sizeof(T),
                      fname + ": dataset " + a.path + " declares " + std::to_string(rows) + " rows, which");
  std::vector<T> v(rows * std::max<hsize_t>(a.cols, 1));
  // HDF5 converts float32 -> double and any integer width -> int64 during the read.
  const hid_t mem = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
  if (!v.empty())
    rcheck(H5Dread(dset.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), fname,
           std::string("read dataset ") + a.path);
  return v;
}

}  // namespace

void validateStructure(const Structure& s, const std::string& where) {
  const std::size_t n = s.particleCount(), m = s.bondCount();
  if (!(std::isfinite(s.voxelSize) && s.voxelSize > 0))
    throw InputError(where + ": voxel_size is " + num(s.voxelSize) +
                     "; expected a finite voxel size > 0 m");
  if (n == 0)
    throw InputError(where + ": /particles/radius is empty; expected at least one particle");
  checkSize(s.position.size(), 3 * n, where, "/particles/position", "3 per particle");
  if (!s.externalArea.empty())
    checkSize(s.externalArea.size(), n, where, "/particles/external_area", "one per particle");
  checkSize(s.pair.size(), 2 * m, where, "/bonds/pair", "2 per bond");
  checkSize(s.bondLength0.size(), m, where, "/bonds/length0", "one per bond");

  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  // |x| <= 1 km: a pellet is millimetres, and +-1.5e308 overflows every distance computed from it
  checkEach(s.position, where, "/particles/position", [](double v) { return std::isfinite(v) && std::fabs(v) <= 1e3; },
            "finite coordinates in m within +-1000 m");
  checkEach(s.radius, where, "/particles/radius", positive, "a finite radius > 0 m");
  checkEach(
      s.externalArea, where, "/particles/external_area",
      [](double v) { return std::isfinite(v) && v >= 0; }, "a finite area >= 0 m^2");
  checkEach(s.bondRadius, where, "/bonds/radius", positive, "a finite bond radius > 0 m");
  checkEach(s.bondLength0, where, "/bonds/length0", positive, "a finite rest length > 0 m");
  for (std::size_t b = 0; b < m; ++b) {
    const std::int64_t i = s.pair[2 * b], j = s.pair[2 * b + 1];
    const auto bad = [&](const std::string& why) {
      throw InputError(where + ": /bonds/pair[" + std::to_string(b) + "] is (" + std::to_string(i) +
                       ", " + std::to_string(j) + "); expected " + why);
    };
    if (i < 0 || j < 0 || i >= std::int64_t(n) || j >= std::int64_t(n))
      bad("particle indices in [0, " + std::to_string(n) + ")");
    if (i == j) bad("two different particles (no self-bond)");
    const double rmin = std::min(s.radius[std::size_t(i)], s.radius[std::size_t(j)]);
    if (s.bondRadius[b] > rmin)
      throw InputError(where + ": /bonds/radius[" + std::to_string(b) + "] is " + num(s.bondRadius[b]) +
                       " m, wider than particle " + std::to_string(s.radius[std::size_t(i)] <= s.radius[std::size_t(j)] ? i : j) +
                       " (radius " + num(rmin) + " m); expected a bond no wider than its smaller particle");
  }
  {  // every pair at most once
    std::vector<std::pair<std::pair<std::int64_t, std::int64_t>, std::size_t>> key(m);
    for (std::size_t b = 0; b < m; ++b)
      key[b] = {{std::min(s.pair[2 * b], s.pair[2 * b + 1]), std::max(s.pair[2 * b], s.pair[2 * b + 1])}, b};
    std::sort(key.begin(), key.end());
    for (std::size_t k = 1; k < m; ++k)
      if (key[k].first == key[k - 1].first)
        throw InputError(where + ": /bonds/pair[" + std::to_string(key[k - 1].second) + "] and [" +
                         std::to_string(key[k].second) + "] both join particles " + std::to_string(key[k].first.first) +
                         " and " + std::to_string(key[k].first.second) + "; expected each pair at most once");
  }
  for (const auto& [key, value] : s.attributes) {
    if (key.empty() || kReservedAttributes.count(key))
      throw InputError(where + ": attribute name '" + key +
                       "' is empty or reserved; expected a provenance name other than "
                       "units, voxel_size, format, format_version");
    if (key.find('\0') != std::string::npos || value.find('\0') != std::string::npos)
      throw InputError(where + ": attribute '" + key + "' contains a NUL character; expected text");
  }
}

void writeStructure(const Structure& s, const std::string& path) {
  validateStructure(s, path);
  const fs::path target(path);
  if (target.extension() == ".xdmf")
    throw InputError("structure file '" + path + "': expected an .h5 name; .xdmf is the sidecar's");
  fs::path sidecar = target;
  sidecar.replace_extension(".xdmf");
  requireWritableParent(target, "structure file");  // also refuses a folder of that name
  requireWritableParent(sidecar, "structure file's sidecar");
  silenceHdf5();

  // Both files are complete under temporary names before either is renamed, so a failure leaves
  // neither a half-written structure nor a sidecar pointing at a missing file.
  AtomicOutput h5(target);
  writeHdf5(s, h5.tmp(), path);
  AtomicOutput xdmf(sidecar);
  xdmf.write(structureXdmf(s, target.filename().string()));
  h5.commit();
  xdmf.commit();
}

Structure readStructure(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": structure file does not exist");
  if (!fs::is_regular_file(path, ec))
    throw InputError(path + ": is not a file; expected a structure .h5");
  silenceHdf5();
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw InputError(path + ": is not an HDF5 file; expected a structure .h5 written by ct2bpm");
  Hid file(rcheck(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path, "open the HDF5 file"),
           H5Fclose);
  const hid_t root = file.get();

  // Root attributes: format and units are checked when present (files made by other tools may
  // lack them); voxel_size is required (DESIGN.md: voxel size in every output's metadata).
  if (auto f = readStringAttribute(root, "format", path, "/"); f && *f != kFormat)
    throw InputError(path + ": root attribute 'format' is '" + *f + "'; expected '" + kFormat +
                     "'");
  if (auto v = readNumberAttribute(root, "format_version", path, "an integer");
      v && (v->cls != H5T_INTEGER || v->i < 1 || v->i > kStructureFormatVersion))
    throw InputError(path + ": root attribute 'format_version' is " +
                     (v->cls == H5T_INTEGER ? std::to_string(v->i) : num(v->f)) +
                     "; expected an integer from 1 to " + std::to_string(kStructureFormatVersion));
  if (auto u = readStringAttribute(root, "units", path, "/"); u && *u != kUnits)
    throw InputError(path + ": root attribute 'units' is '" + *u + "'; expected '" + kUnits + "'");
  auto vs = readNumberAttribute(root, "voxel_size", path, "the voxel size in m (float64)");
  if (!vs || vs->cls != H5T_FLOAT)
    throw InputError(path + ": root attribute 'voxel_size' is " + (vs ? "not a float" : "missing") +
                     "; expected the voxel size in m (float64)");

  Structure s;
  s.voxelSize = vs->f;
  hsize_t n = 0, rows = 0, m = 0;
  s.position =
      readArray<double>(root, {"/particles/position", H5T_FLOAT, 3, "m", "particle centres in m"},
                        path, n, std::nullopt, "");
  const std::string perParticle =
      "one per particle, as /particles/position has " + std::to_string(n) + " rows";
  s.radius =
      readArray<double>(root, {"/particles/radius", H5T_FLOAT, 0, "m", "particle radii in m"}, path,
                        rows, n, perParticle.c_str());
  if (H5Lexists(root, "/particles/external_area", H5P_DEFAULT) > 0)
    s.externalArea = readArray<double>(
        root, {"/particles/external_area", H5T_FLOAT, 0, "m^2", "external areas in m^2"}, path,
        rows, n, perParticle.c_str());
  s.pair =
      readArray<std::int64_t>(root, {"/bonds/pair", H5T_INTEGER, 2, "1", "bonded particle indices"},
                              path, m, std::nullopt, "");
  const std::string perBond = "one per bond, as /bonds/pair has " + std::to_string(m) + " rows";
  s.bondRadius = readArray<double>(root, {"/bonds/radius", H5T_FLOAT, 0, "m", "bond radii in m"},
                                   path, rows, m, perBond.c_str());
  s.bondLength0 =
      readArray<double>(root, {"/bonds/length0", H5T_FLOAT, 0, "m", "bond rest lengths in m"}, path,
                        rows, m, perBond.c_str());

  // Provenance: every other root attribute. Names are collected first because the iteration
  // callback is C code that exceptions must not cross.
  std::vector<std::string> names;
  rcheck(H5Aiterate2(
             root, H5_INDEX_NAME, H5_ITER_INC, nullptr,
             [](hid_t, const char* name, const H5A_info_t*, void* out) -> herr_t {
               static_cast<std::vector<std::string>*>(out)->push_back(name);
               return 0;
             },
             &names),
         path, "list the root attributes");
  for (const std::string& name : names) {
    if (kReservedAttributes.count(name)) continue;
    Hid attr(rcheck(H5Aopen(root, name.c_str(), H5P_DEFAULT), path,
                    "open root attribute '" + name + "'"),
             H5Aclose);
    Hid type(
        rcheck(H5Aget_type(attr.get()), path, "read the type of root attribute '" + name + "'"),
        H5Tclose);
    if (H5Tget_class(type.get()) == H5T_STRING) {
      s.attributes[name] = *readStringAttribute(root, name, path, "/");
    } else {
      // Numbers written by other tools (e.g. h5py: seed=42) are kept as their text.
      auto v = readNumberAttribute(root, name, path, "a string or a single number (provenance)");
      s.attributes[name] = v->cls == H5T_FLOAT ? num(v->f) : std::to_string(v->i);
    }
  }
  validateStructure(s, path);
  return s;
}

}  // namespace pbpm
