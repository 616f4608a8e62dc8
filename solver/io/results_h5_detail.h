#pragma once
// The HDF5 plumbing of the results file, shared by its writer and reader (results_h5.cpp: file,
// snapshots; results_checkpoint.cpp: checkpoints and --restart). Internal to solver/io.
#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "common/error.h"
#include "common/memory.h"
#include "solver/state.h"
#include "structure/hdf5_handle.h"

namespace pbpm::results_detail {

// ------------------------------------------------------------------------------------------------
// HDF5 plumbing

using h5::Hid;
using h5::hdf5Error;
using h5::silenceHdf5;

// A failed write is an output that cannot be written (disk full, quota, I/O error): exit 2, with
// the system's reason (runScene names the file).
inline hid_t wcheck(hid_t r, const std::string& what) {
  if (r < 0) throw OutputError("HDF5 failed to " + what + " (" + hdf5Error() + ")");
  return r;
}

template <class E> hid_t memType();
template <> inline hid_t memType<double>() { return H5T_NATIVE_DOUBLE; }
template <> inline hid_t memType<std::uint64_t>() { return H5T_NATIVE_UINT64; }
template <> inline hid_t memType<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> inline hid_t memType<std::uint32_t>() { return H5T_NATIVE_UINT32; }
template <> inline hid_t memType<std::uint16_t>() { return H5T_NATIVE_UINT16; }
template <> inline hid_t memType<std::uint8_t>() { return H5T_NATIVE_UINT8; }
template <class E> hid_t fileType();
template <> inline hid_t fileType<double>() { return H5T_IEEE_F64LE; }
template <> inline hid_t fileType<std::uint64_t>() { return H5T_STD_U64LE; }
template <> inline hid_t fileType<std::int64_t>() { return H5T_STD_I64LE; }
template <> inline hid_t fileType<std::uint32_t>() { return H5T_STD_U32LE; }
template <> inline hid_t fileType<std::uint16_t>() { return H5T_STD_U16LE; }
template <> inline hid_t fileType<std::uint8_t>() { return H5T_STD_U8LE; }

inline Hid group(hid_t loc, const std::string& name) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0) return Hid(wcheck(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), "open " + name), H5Gclose);
  Hid lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  return Hid(wcheck(H5Gcreate2(loc, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), "create " + name), H5Gclose);
}

inline void stringAttr(hid_t loc, const char* name, const std::string& value) {
  if (H5Aexists(loc, name) > 0) H5Adelete(loc, name);
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  Hid space(H5Screate(H5S_SCALAR), H5Sclose);
  Hid a(wcheck(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), std::string("create attribute ") + name), H5Aclose);
  const char* p = value.c_str();
  wcheck(H5Awrite(a, type, &p), std::string("write attribute ") + name);
}

template <class E>
void scalarAttr(hid_t loc, const char* name, E value) {
  if (H5Aexists(loc, name) > 0) H5Adelete(loc, name);
  Hid space(H5Screate(H5S_SCALAR), H5Sclose);
  Hid a(wcheck(H5Acreate2(loc, name, fileType<E>(), space, H5P_DEFAULT, H5P_DEFAULT), std::string("create attribute ") + name),
        H5Aclose);
  wcheck(H5Awrite(a, memType<E>(), &value), std::string("write attribute ") + name);
}

// An extendable dataset of rows x cols (cols 0: 1-D): the checkpoint, the history and the events,
// chunked with an unlimited first dimension and rewritten in place, so periodic checkpoints do not
// grow the file. (Fixed-size datasets, snapshots and the topology: putStored below.)
template <class E>
void put(hid_t loc, const std::string& name, const E* data, hsize_t rows, hsize_t cols, const char* units) {
  const int rank = cols ? 2 : 1;
  const hsize_t dims[2] = {rows, cols};
  Hid d;
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0) {
    d = Hid(wcheck(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open " + name), H5Dclose);
    wcheck(H5Dset_extent(d, dims), "resize " + name);
  } else {
    Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(dcpl, 0);
    const hsize_t maxDims[2] = {H5S_UNLIMITED, cols};
    // 1-D: 8 KiB chunks (history grows row by row); N x 3: sized to the array (fixed sizes).
    const hsize_t chunk[2] = {cols ? std::clamp<hsize_t>(rows, 64, 4096) : hsize_t(1024), cols};
    H5Pset_chunk(dcpl, rank, chunk);
    Hid fspace(H5Screate_simple(rank, dims, maxDims), H5Sclose);
    d = Hid(wcheck(H5Dcreate2(loc, name.c_str(), fileType<E>(), fspace, H5P_DEFAULT, dcpl, H5P_DEFAULT), "create " + name),
            H5Dclose);
    if (units) stringAttr(d, "units", units);
  }
  if (rows > 0) wcheck(H5Dwrite(d, memType<E>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

// A fixed-size dataset of a snapshot or the topology (docs/results.md, "Size"): real fields as
// float64 or, with float32, as float32 (HDF5 converts on write and on read); chunked by 64 Ki rows
// with byte shuffle + deflate at level `deflate` > 0. Integer fields (flags, bond states, the
// topology's index lists) are always compressed at level 1: they are mostly runs and steps.
struct Storage {
  bool float32 = false;
  int deflate = 0;
};

template <class E>
void putStored(hid_t loc, const std::string& name, const E* data, hsize_t rows, hsize_t cols, const char* units,
               const Storage& st) {
  constexpr bool real = std::is_floating_point_v<E>;
  const int level = real ? st.deflate : 1;
  const int rank = cols ? 2 : 1;
  const hsize_t dims[2] = {rows, cols};
  Hid space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(dcpl, 0);
  if (level > 0 && rows > 0) {
    const hsize_t chunk[2] = {std::min<hsize_t>(rows, 65536), cols};
    wcheck(H5Pset_chunk(dcpl, rank, chunk), "chunk " + name);
    wcheck(H5Pset_shuffle(dcpl), "shuffle " + name);
    wcheck(H5Pset_deflate(dcpl, unsigned(level)), "deflate " + name);
  }
  const hid_t ftype = real && st.float32 ? H5T_IEEE_F32LE : fileType<E>();
  Hid d(wcheck(H5Dcreate2(loc, name.c_str(), ftype, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), "create " + name), H5Dclose);
  if (units) stringAttr(d, "units", units);
  if (rows > 0) wcheck(H5Dwrite(d, memType<E>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}
template <class E>
void putStored(hid_t loc, const std::string& name, const std::vector<E>& v, const char* units, const Storage& st) {
  putStored(loc, name, v.data(), v.size(), 0, units, st);
}
inline void putStored(hid_t loc, const std::string& name, const std::vector<Vec3d>& v, const char* units,
                      const Storage& st) {
  putStored(loc, name, reinterpret_cast<const double*>(v.data()), v.size(), 3, units, st);
}

template <class E>
void put(hid_t loc, const std::string& name, const std::vector<E>& v, const char* units) {
  put(loc, name, v.data(), v.size(), 0, units);
}
inline void put(hid_t loc, const std::string& name, const std::vector<Vec3d>& v, const char* units) {
  put(loc, name, reinterpret_cast<const double*>(v.data()), v.size(), 3, units);
}
inline void put(hid_t loc, const std::string& name, const std::vector<ParticlePair>& v) {
  put(loc, name, reinterpret_cast<const std::uint32_t*>(v.data()), v.size(), 2, "1");
}

// Reading (bad input: exit 2).
class Reader {
public:
  Reader(hid_t file, std::string where) : f_(file), where_(std::move(where)) {}
  bool exists(const std::string& path) const {
    // Every link of the path must exist (H5Lexists does not check intermediate ones).
    std::string sofar;
    std::stringstream ss(path);
    for (std::string part; std::getline(ss, part, '/');) {
      if (part.empty()) continue;
      sofar += "/" + part;
      if (H5Lexists(f_, sofar.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    return true;
  }
  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw InputError(where_ + ": " + path + " " + what);
  }
  template <class E>
  std::vector<E> read(const std::string& path, hsize_t cols, hsize_t rows = ~hsize_t(0)) const {
    if (!exists(path)) fail(path, "is missing; expected a results file with a checkpoint (bpm-run --out)");
    Hid d(H5Dopen2(f_, path.c_str(), H5P_DEFAULT), H5Dclose);
    Hid space(H5Dget_space(d), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space);
    hsize_t dims[2] = {0, 0};
    if (rank != (cols ? 2 : 1)) fail(path, "has rank " + std::to_string(rank) + "; expected " + std::to_string(cols ? 2 : 1));
    H5Sget_simple_extent_dims(space, dims, nullptr);
    if (cols && dims[1] != cols) fail(path, "has " + std::to_string(dims[1]) + " columns; expected " + std::to_string(cols));
    if (rows != ~hsize_t(0) && dims[0] != rows)
      fail(path, "has " + std::to_string(dims[0]) + " rows; expected " + std::to_string(rows));
    requireFitsInMemory(double(dims[0]) * double(cols ? cols : 1) * sizeof(E),
                        where_ + ": " + path + " declares " + std::to_string(dims[0]) + " rows, which");
    std::vector<E> out(dims[0] * (cols ? cols : 1));
    if (!out.empty() && H5Dread(d, memType<E>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
      fail(path, "cannot be read: " + hdf5Error());
    return out;
  }
  std::vector<Vec3d> vec3(const std::string& path, hsize_t rows = ~hsize_t(0)) const {
    const std::vector<double> v = read<double>(path, 3, rows);
    std::vector<Vec3d> out(v.size() / 3);
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = {v[3 * k], v[3 * k + 1], v[3 * k + 2]};
    return out;
  }
  std::vector<ParticlePair> pairs(const std::string& path, hsize_t rows = ~hsize_t(0)) const {
    const std::vector<std::uint32_t> v = read<std::uint32_t>(path, 2, rows);
    std::vector<ParticlePair> out(v.size() / 2);
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = {v[2 * k], v[2 * k + 1]};
    return out;
  }
  template <class E>
  E attr(const std::string& obj, const char* name) const {
    Hid o(H5Oopen(f_, obj.c_str(), H5P_DEFAULT), H5Oclose);
    if (o < 0 || H5Aexists(o, name) <= 0) fail(obj, std::string("has no attribute ") + name);
    Hid a(H5Aopen(o, name, H5P_DEFAULT), H5Aclose);
    E v{};
    if (H5Aread(a, memType<E>(), &v) < 0) fail(obj, std::string("attribute ") + name + " cannot be read");
    return v;
  }
  std::string stringAttr(const std::string& obj, const char* name) const {
    Hid o(H5Oopen(f_, obj.c_str(), H5P_DEFAULT), H5Oclose);
    if (o < 0 || H5Aexists(o, name) <= 0) return "";
    Hid a(H5Aopen(o, name, H5P_DEFAULT), H5Aclose);
    Hid type(H5Aget_type(a), H5Tclose);
    if (H5Tget_class(type) != H5T_STRING) fail(obj, std::string("attribute ") + name + " is not a string");
    std::string out;
    if (H5Tis_variable_str(type) > 0) {
      Hid mem(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mem, H5T_VARIABLE);
      H5Tset_cset(mem, H5Tget_cset(type));
      char* p = nullptr;
      if (H5Aread(a, mem, &p) < 0) fail(obj, std::string("attribute ") + name + " cannot be read");
      if (p) out = p;
      Hid space(H5Aget_space(a), H5Sclose);
      H5Dvlen_reclaim(mem, space, H5P_DEFAULT, &p);
    } else {
      out.resize(H5Tget_size(type));
      H5Aread(a, type, out.data());
      out = out.c_str();
    }
    return out;
  }

private:
  hid_t f_;
  std::string where_;
};

inline std::string snapshotName(std::size_t index) {
  char b[32];
  std::snprintf(b, sizeof b, "/snapshots/%06zu", index);
  return b;
}

inline std::vector<std::uint8_t> brokenFlags(const std::vector<std::uint8_t>& status) {
  std::vector<std::uint8_t> out(status.size());
  for (std::size_t k = 0; k < status.size(); ++k) out[k] = status[k] != kBondIntact;
  return out;
}

}  // namespace pbpm::results_detail
