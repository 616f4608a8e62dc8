#include "solver/io/results_h5.h"

#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/error.h"
#include "common/sha256.h"
#include "structure/hdf5_handle.h"

namespace pbpm {

static_assert(sizeof(Vec3d) == 3 * sizeof(double), "Vec3d is written as N x 3 float64");
static_assert(sizeof(ParticlePair) == 2 * sizeof(std::uint32_t), "ParticlePair is written as M x 2 uint32");

namespace {

namespace fs = std::filesystem;

// ------------------------------------------------------------------------------------------------
// HDF5 plumbing

using h5::Hid;
using h5::hdf5Error;
using h5::silenceHdf5;

// Writing failures are internal/environment failures (exit 1).
hid_t wcheck(hid_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error("results.h5: HDF5 failed to " + what + ": " + hdf5Error());
  return r;
}

template <class E> hid_t memType();
template <> hid_t memType<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t memType<std::uint64_t>() { return H5T_NATIVE_UINT64; }
template <> hid_t memType<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> hid_t memType<std::uint32_t>() { return H5T_NATIVE_UINT32; }
template <> hid_t memType<std::uint16_t>() { return H5T_NATIVE_UINT16; }
template <> hid_t memType<std::uint8_t>() { return H5T_NATIVE_UINT8; }
template <class E> hid_t fileType();
template <> hid_t fileType<double>() { return H5T_IEEE_F64LE; }
template <> hid_t fileType<std::uint64_t>() { return H5T_STD_U64LE; }
template <> hid_t fileType<std::int64_t>() { return H5T_STD_I64LE; }
template <> hid_t fileType<std::uint32_t>() { return H5T_STD_U32LE; }
template <> hid_t fileType<std::uint16_t>() { return H5T_STD_U16LE; }
template <> hid_t fileType<std::uint8_t>() { return H5T_STD_U8LE; }

Hid group(hid_t loc, const std::string& name) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0) return Hid(wcheck(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), "open " + name), H5Gclose);
  Hid lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  return Hid(wcheck(H5Gcreate2(loc, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT), "create " + name), H5Gclose);
}

void stringAttr(hid_t loc, const char* name, const std::string& value) {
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

// rows x cols (cols 0: 1-D). Extendable datasets (checkpoint, history, events) are chunked with an
// unlimited first dimension and rewritten in place, so periodic checkpoints do not grow the file.
template <class E>
void put(hid_t loc, const std::string& name, const E* data, hsize_t rows, hsize_t cols, const char* units,
         bool extendable) {
  const int rank = cols ? 2 : 1;
  const hsize_t dims[2] = {rows, cols};
  Hid space(H5Screate_simple(rank, dims, nullptr), H5Sclose);
  Hid d;
  if (extendable && H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0) {
    d = Hid(wcheck(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open " + name), H5Dclose);
    wcheck(H5Dset_extent(d, dims), "resize " + name);
  } else {
    Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(dcpl, 0);
    Hid fspace;
    if (extendable || rows == 0) {
      const hsize_t maxDims[2] = {H5S_UNLIMITED, cols};
      // 1-D: 8 KiB chunks (history grows row by row); N x 3: sized to the array (fixed sizes).
      const hsize_t chunk[2] = {cols ? std::clamp<hsize_t>(rows, 64, 4096) : hsize_t(1024), cols};
      H5Pset_chunk(dcpl, rank, chunk);
      fspace = Hid(H5Screate_simple(rank, dims, maxDims), H5Sclose);
    } else {
      fspace = Hid(H5Screate_simple(rank, dims, nullptr), H5Sclose);
    }
    d = Hid(wcheck(H5Dcreate2(loc, name.c_str(), fileType<E>(), fspace, H5P_DEFAULT, dcpl, H5P_DEFAULT), "create " + name),
            H5Dclose);
    if (units) stringAttr(d, "units", units);
  }
  if (rows > 0) wcheck(H5Dwrite(d, memType<E>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name);
}

template <class E>
void put(hid_t loc, const std::string& name, const std::vector<E>& v, const char* units, bool ext) {
  put(loc, name, v.data(), v.size(), 0, units, ext);
}
void put(hid_t loc, const std::string& name, const std::vector<Vec3d>& v, const char* units, bool ext) {
  put(loc, name, reinterpret_cast<const double*>(v.data()), v.size(), 3, units, ext);
}
void put(hid_t loc, const std::string& name, const std::vector<ParticlePair>& v, bool ext) {
  put(loc, name, reinterpret_cast<const std::uint32_t*>(v.data()), v.size(), 2, "1", ext);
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

std::string snapshotName(std::size_t index) {
  char b[32];
  std::snprintf(b, sizeof b, "/snapshots/%06zu", index);
  return b;
}

std::vector<std::uint8_t> brokenFlags(const std::vector<std::uint8_t>& status) {
  std::vector<std::uint8_t> out(status.size());
  for (std::size_t k = 0; k < status.size(); ++k) out[k] = status[k] != kBondIntact;
  return out;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Writer

ResultsWriter::ResultsWriter(const std::string& path, const ResultsInfo& info, const State<double>& s)
    : path_(path), precision_(info.precision), mechanicsFields_(info.mechanicsFields) {
  if (precision_ != "double" && precision_ != "float")
    throw std::logic_error("ResultsWriter: precision '" + precision_ + "'; expected double or float");
  silenceHdf5();
  Hid fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_obj_track_times(fcpl, 0);
  file_ = wcheck(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT), "create " + path);
  const hid_t f = file_;
  stringAttr(f, "format", "pelletbpm-results");
  scalarAttr<std::int64_t>(f, "format_version", kResultsFormatVersion);
  stringAttr(f, "units", "SI (m, kg, s, N, N m, J, rad/s)");
  stringAttr(f, "scene", info.scene);
  stringAttr(f, "scene_file", info.sceneFile);
  stringAttr(f, "structure_file", info.structureFile);
  stringAttr(f, "backend", info.backend);
  stringAttr(f, "precision", precision_);
  stringAttr(f, "restarted_from", info.restartedFrom);
  scalarAttr<std::int64_t>(f, "complete", 0);
  stringAttr(f, "stop_reason", "running");
  Hid topo = group(f, "topology");
  std::vector<std::int64_t> pair(2 * s.bonds.size()), poly(s.particles.size());
  for (std::size_t k = 0; k < s.bonds.size(); ++k) pair[2 * k] = s.bonds.pair[k].i, pair[2 * k + 1] = s.bonds.pair[k].j;
  for (std::size_t k = 0; k < poly.size(); ++k) poly[k] = static_cast<std::int64_t>(k);
  put(topo, "bond_pair", pair.data(), s.bonds.size(), 2, "1", false);
  put(topo, "polyvertex", poly, "1", false);
  group(f, "snapshots");
}

ResultsWriter::~ResultsWriter() {
  if (file_ >= 0) H5Fclose(file_);
}

void ResultsWriter::snapshot(const State<double>& s, const std::vector<FieldRef>& particleFields,
                             const std::vector<FieldRef>& bondFields) {
  const std::size_t index = snapshots_.size();
  Hid g = group(file_, snapshotName(index));
  scalarAttr<double>(g, "time", s.time);
  scalarAttr<std::uint64_t>(g, "step", s.step);
  Hid p = group(g, "particles");
  const ParticleArrays<double>& q = s.particles;
  put(p, "position", q.position, "m", false);
  if (mechanicsFields_) {
    put(p, "velocity", q.velocity, "m/s", false);
    put(p, "angular_velocity", q.angularVelocity, "rad/s", false);
    put(p, "force", q.force, "N", false);
    put(p, "torque", q.torque, "N m", false);
  }
  put(p, "radius", q.radius, "m", false);
  put(p, "mass", q.mass, "kg", false);
  put(p, "flags", q.flags, "1", false);
  Hid b = group(g, "bonds");
  put(b, "radius", s.bonds.radius, "m", false);
  put(b, "broken", brokenFlags(s.bonds.status), "1", false);
  if (mechanicsFields_) {
    put(b, "rest_length", s.bonds.restLength, "m", false);
    put(b, "status", s.bonds.status, "1", false);
    put(b, "shear_force", s.bonds.shearForce, "N", false);
    put(b, "bending_moment", s.bonds.bendingMoment, "N m", false);
    put(b, "torsion_moment", s.bonds.torsionMoment, "N m", false);
  }
  std::vector<Vec3d> wallPoint;
  for (const auto& w : s.walls.plane) wallPoint.push_back(w.point);
  Hid w = group(g, "walls");
  put(w, "point", wallPoint, "m", false);
  SnapshotInfo info{index, s.step, s.time, {}, {}, mechanicsFields_};
  for (const FieldRef& f : particleFields) {
    put(p, f.name, *f.data, f.unit.c_str(), false);
    info.particleFields.push_back(f.name);
  }
  for (const FieldRef& f : bondFields) {
    put(b, f.name, *f.data, f.unit.c_str(), false);
    info.bondFields.push_back(f.name);
  }
  snapshots_.push_back(info);
}

void ResultsWriter::copySnapshots(const std::string& from, std::uint64_t maxStep,
                                  const std::function<bool(std::uint64_t, double)>& keep,
                                  const std::vector<std::string>& particleFields,
                                  const std::vector<std::string>& bondFields) {
  Hid src(H5Fopen(from.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (src < 0) throw InputError(from + ": cannot be opened as HDF5 to copy its snapshots");
  Reader r(src, from);
  for (std::size_t k = 0;; ++k) {
    const std::string name = snapshotName(k);
    if (!r.exists(name)) break;
    const auto step = r.attr<std::uint64_t>(name, "step");
    if (step > maxStep) break;
    const double time = r.attr<double>(name, "time");
    if (!keep(step, time)) continue;
    const std::string to = snapshotName(snapshots_.size());
    wcheck(H5Ocopy(src, name.c_str(), file_, to.c_str(), H5P_DEFAULT, H5P_DEFAULT), "copy " + name + " from " + from);
    snapshots_.push_back({snapshots_.size(), step, time, particleFields, bondFields, mechanicsFields_});
  }
}

// SHA-256 over every array and scalar of a checkpoint's state, in one fixed order, as the writer
// holds them and as the reader rebuilds them (same types, same bytes): a checkpoint is restarted
// only if this matches the `checksum` stored with it.
std::string checkpointChecksum(const State<double>& s, const TransportState* t) {
  Sha256 h;
  const auto add = [&h](const auto& v) {
    if (!v.empty()) h.update(v.data(), v.size() * sizeof(v[0]));
  };
  const auto one = [&h](const auto& x) { h.update(&x, sizeof x); };
  one(s.time), one(s.step);
  const ParticleArrays<double>& p = s.particles;
  add(p.position), add(p.velocity), add(p.angularVelocity), add(p.force), add(p.torque), add(p.radius), add(p.mass),
      add(p.inertia), add(p.material), add(p.flags);
  const BondArrays<double>& b = s.bonds;
  add(b.pair), add(b.radius), add(b.restLength), add(b.material), add(b.shearForce), add(b.bendingMoment),
      add(b.torsionMoment), add(b.status);
  for (const auto& w : s.walls.plane) one(w.point), one(w.normal), one(w.velocity);
  add(s.walls.material), add(s.wallShear), add(s.contacts.pair), add(s.contacts.shear);
  if (t) {
    one(t->time), one(t->step), one(t->heatIn), one(t->sensible), one(t->latent), one(t->reaction), one(t->evaporated),
        one(t->volatiles), one(t->lastLimit), one(t->surfaceBroken), one(t->surfaceTime);
    add(t->temperature), add(t->moisture), add(t->biomass), add(t->charMass), add(t->porosity), add(t->radius),
        add(t->externalArea), add(t->area0), add(t->bondRadius), add(t->bondLength), add(t->bondIntact),
        add(t->charOnset);
  }
  return h.hex();
}

void ResultsWriter::checkpoint(const State<double>& s, const RunLog& log, const HistoryTable& h,
                               const TransportState* t) {
  const hid_t f = file_;
  Hid hist = group(f, "history");
  {
    std::string names, units, integer;
    for (std::size_t c = 0; c < h.names.size(); ++c) {
      names += (c ? "\n" : "") + h.names[c];
      units += (c ? "\n" : "") + h.units[c];
      integer += h.integer[c] ? '1' : '0';
    }
    stringAttr(hist, "columns", names);
    stringAttr(hist, "column_units", units);
    stringAttr(hist, "column_integer", integer);
  }
  for (std::size_t c = 0; c < h.names.size(); ++c) {
    if (h.integer[c]) {
      std::vector<std::uint64_t> v(h.columns[c].begin(), h.columns[c].end());
      put(hist, h.names[c], v, h.units[c].c_str(), true);
    } else {
      put(hist, h.names[c], h.columns[c], h.units[c].c_str(), true);
    }
  }
  {
    Hid e = group(f, "events/broken_bonds");
    std::vector<std::uint64_t> step;
    std::vector<double> time;
    std::vector<std::uint32_t> bond;
    std::vector<std::uint8_t> mode;
    std::vector<Vec3d> pos;
    for (const BreakEvent& b : log.broken)
      step.push_back(b.step), time.push_back(b.time), bond.push_back(b.bond), mode.push_back(b.mode),
          pos.push_back(b.position);
    put(e, "step", step, "1", true);
    put(e, "time", time, "s", true);
    put(e, "bond", bond, "1", true);
    put(e, "mode", mode, "1", true);
    put(e, "position", pos, "m", true);
  }
  {
    Hid e = group(f, "events/removed_particles");
    std::vector<std::uint64_t> step;
    std::vector<double> time;
    std::vector<std::uint32_t> particle;
    std::vector<Vec3d> pos;
    for (const RemovalEvent& r : log.removed)
      step.push_back(r.step), time.push_back(r.time), particle.push_back(r.particle), pos.push_back(r.position);
    put(e, "step", step, "1", true);
    put(e, "time", time, "s", true);
    put(e, "particle", particle, "1", true);
    put(e, "position", pos, "m", true);
  }
  // Two slots: the new checkpoint goes into the one not in use, and only once it is complete and
  // flushed does the root attribute checkpoint_slot (and the soft link /checkpoint) name it. A
  // kill while writing leaves the previous checkpoint in force.
  const std::string slot = slot_ == "checkpoint_a" ? "checkpoint_b" : "checkpoint_a";
  Hid c = group(f, slot);
  scalarAttr<double>(c, "time", s.time);
  scalarAttr<std::uint64_t>(c, "broken_events", log.broken.size());
  scalarAttr<std::uint64_t>(c, "removed_events", log.removed.size());
  scalarAttr<std::uint64_t>(c, "step", s.step);
  scalarAttr<double>(c, "energy_budget", log.energyBudget);
  scalarAttr<std::uint64_t>(c, "history_rows", h.rows());
  scalarAttr<std::uint64_t>(c, "snapshots", snapshots_.size());
  stringAttr(c, "precision", precision_);
  const ParticleArrays<double>& q = s.particles;
  Hid p = group(c, "particles");
  put(p, "position", q.position, "m", true);
  put(p, "velocity", q.velocity, "m/s", true);
  put(p, "angular_velocity", q.angularVelocity, "rad/s", true);
  put(p, "force", q.force, "N", true);
  put(p, "torque", q.torque, "N m", true);
  put(p, "radius", q.radius, "m", true);
  put(p, "mass", q.mass, "kg", true);
  put(p, "inertia", q.inertia, "kg m^2", true);
  put(p, "material", q.material, "1", true);
  put(p, "flags", q.flags, "1", true);
  const BondArrays<double>& b = s.bonds;
  Hid bg = group(c, "bonds");
  put(bg, "pair", b.pair, true);
  put(bg, "radius", b.radius, "m", true);
  put(bg, "rest_length", b.restLength, "m", true);
  put(bg, "material", b.material, "1", true);
  put(bg, "shear_force", b.shearForce, "N", true);
  put(bg, "bending_moment", b.bendingMoment, "N m", true);
  put(bg, "torsion_moment", b.torsionMoment, "N m", true);
  put(bg, "status", b.status, "1", true);
  Hid wg = group(c, "walls");
  std::vector<Vec3d> point, normal, velocity;
  for (const auto& w : s.walls.plane) point.push_back(w.point), normal.push_back(w.normal), velocity.push_back(w.velocity);
  put(wg, "point", point, "m", true);
  put(wg, "normal", normal, "1", true);
  put(wg, "velocity", velocity, "m/s", true);
  put(wg, "material", s.walls.material, "1", true);
  put(c, "wall_shear", s.wallShear, "m", true);
  Hid cg = group(c, "contacts");
  put(cg, "pair", s.contacts.pair, true);
  put(cg, "shear", s.contacts.shear, "m", true);
  if (t) {
    Hid tg = group(c, "transport");
    scalarAttr<double>(tg, "time", t->time);
    scalarAttr<std::uint64_t>(tg, "step", t->step);
    scalarAttr<double>(tg, "heat_in", t->heatIn);
    scalarAttr<double>(tg, "sensible", t->sensible);
    scalarAttr<double>(tg, "latent", t->latent);
    scalarAttr<double>(tg, "reaction", t->reaction);
    scalarAttr<double>(tg, "evaporated", t->evaporated);
    scalarAttr<double>(tg, "volatiles", t->volatiles);
    scalarAttr<double>(tg, "last_limit", t->lastLimit);
    scalarAttr<std::uint64_t>(tg, "surface_broken", t->surfaceBroken);
    scalarAttr<double>(tg, "surface_time", t->surfaceTime);
    put(tg, "temperature", t->temperature, "K", true);
    put(tg, "moisture_mass", t->moisture, "kg", true);
    put(tg, "biomass_mass", t->biomass, "kg", true);
    put(tg, "char_mass", t->charMass, "kg", true);
    put(tg, "porosity", t->porosity, "1", true);
    put(tg, "radius", t->radius, "m", true);
    put(tg, "external_area", t->externalArea, "m^2", true);
    put(tg, "area0", t->area0, "m^2", true);
    put(tg, "bond_radius", t->bondRadius, "m", true);
    put(tg, "bond_length", t->bondLength, "m", true);
    put(tg, "bond_intact", t->bondIntact, "1", true);
    if (!t->charOnset.empty()) put(tg, "char_onset_time", t->charOnset, "s", true);
  } else if (H5Lexists(c, "transport", H5P_DEFAULT) > 0) {
    H5Ldelete(c, "transport", H5P_DEFAULT);
  }
  stringAttr(c, "checksum", checkpointChecksum(s, t));
  wcheck(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush " + path_);
  stringAttr(f, "checkpoint_slot", slot);
  if (H5Lexists(f, "checkpoint", H5P_DEFAULT) > 0) H5Ldelete(f, "checkpoint", H5P_DEFAULT);
  wcheck(H5Lcreate_soft(("/" + slot).c_str(), f, "checkpoint", H5P_DEFAULT, H5P_DEFAULT), "link /checkpoint");
  wcheck(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush " + path_);
  slot_ = slot;
}

void ResultsWriter::finish(bool complete, const std::string& stopReason) {
  scalarAttr<std::int64_t>(file_, "complete", complete ? 1 : 0);
  stringAttr(file_, "stop_reason", stopReason);
  const hid_t f = file_;
  file_ = -1;
  wcheck(H5Fclose(f), "close " + path_);
}

// ------------------------------------------------------------------------------------------------
// Reader

Checkpoint readCheckpoint(const std::string& path) {
  silenceHdf5();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError("restart file '" + path + "' does not exist (--restart)");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path + ": not an HDF5 file; expected a results.h5 of bpm-run (--restart)");
  Hid f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (f < 0) throw InputError(path + ": cannot be opened: " + hdf5Error());
  Reader r(f, path);
  if (r.stringAttr("/", "format") != "pelletbpm-results")
    throw InputError(path + ": attribute format is '" + r.stringAttr("/", "format") + "'; expected 'pelletbpm-results'");
  // The committed slot (files from before the two slots: /checkpoint itself).
  std::string C = "/checkpoint";
  if (H5Aexists(f, "checkpoint_slot") > 0) {
    const std::string slot = r.stringAttr("/", "checkpoint_slot");
    if (slot != "checkpoint_a" && slot != "checkpoint_b")
      r.fail("/", "attribute checkpoint_slot is '" + slot + "'; expected checkpoint_a or checkpoint_b");
    C = "/" + slot;
  }
  if (!r.exists(C)) r.fail(C, "is missing; the run wrote no checkpoint");
  Checkpoint cp;
  cp.scene = r.stringAttr("/", "scene");
  cp.sceneFile = r.stringAttr("/", "scene_file");
  cp.structureFile = r.stringAttr("/", "structure_file");
  // Files written before float runs existed say "float64" (or nothing): double runs.
  cp.precision = r.stringAttr(C, "precision");
  if (cp.precision.empty() || cp.precision == "float64") cp.precision = "double";
  if (cp.precision != "double" && cp.precision != "float")
    r.fail(C, "attribute precision is '" + cp.precision + "'; expected 'double' or 'float'");
  State<double>& s = cp.state;
  s.time = r.attr<double>(C, "time");
  s.step = r.attr<std::uint64_t>(C, "step");
  cp.log.energyBudget = r.attr<double>(C, "energy_budget");
  const std::string P = C + "/particles/", B = C + "/bonds/", W = C + "/walls/";
  ParticleArrays<double>& p = s.particles;
  p.position = r.vec3(P + "position");
  const hsize_t n = p.position.size();
  p.velocity = r.vec3(P + "velocity", n);
  p.angularVelocity = r.vec3(P + "angular_velocity", n);
  p.force = r.vec3(P + "force", n);
  p.torque = r.vec3(P + "torque", n);
  p.radius = r.read<double>(P + "radius", 0, n);
  p.mass = r.read<double>(P + "mass", 0, n);
  p.inertia = r.read<double>(P + "inertia", 0, n);
  p.material = r.read<std::uint16_t>(P + "material", 0, n);
  p.flags = r.read<std::uint8_t>(P + "flags", 0, n);
  BondArrays<double>& b = s.bonds;
  b.pair = r.pairs(B + "pair");
  const hsize_t m = b.pair.size();
  b.radius = r.read<double>(B + "radius", 0, m);
  b.restLength = r.read<double>(B + "rest_length", 0, m);
  b.material = r.read<std::uint16_t>(B + "material", 0, m);
  b.shearForce = r.vec3(B + "shear_force", m);
  b.bendingMoment = r.vec3(B + "bending_moment", m);
  b.torsionMoment = r.read<double>(B + "torsion_moment", 0, m);
  b.status = r.read<std::uint8_t>(B + "status", 0, m);
  const std::vector<Vec3d> point = r.vec3(W + "point");
  const hsize_t w = point.size();
  const std::vector<Vec3d> normal = r.vec3(W + "normal", w), velocity = r.vec3(W + "velocity", w);
  for (hsize_t k = 0; k < w; ++k) s.walls.plane.push_back({point[k], normal[k], velocity[k]});
  s.walls.material = r.read<std::uint16_t>(W + "material", 0, w);
  s.walls.name.assign(w, "");
  s.wallShear = r.vec3(C + "/wall_shear", n * w);
  s.contacts.pair = r.pairs(C + "/contacts/pair");
  s.contacts.shear = r.vec3(C + "/contacts/shear", s.contacts.pair.size());

  const std::vector<std::uint64_t> bs = r.read<std::uint64_t>("/events/broken_bonds/step", 0);
  const std::vector<double> bt = r.read<double>("/events/broken_bonds/time", 0, bs.size());
  const std::vector<std::uint32_t> bb = r.read<std::uint32_t>("/events/broken_bonds/bond", 0, bs.size());
  const std::vector<std::uint8_t> bm = r.read<std::uint8_t>("/events/broken_bonds/mode", 0, bs.size());
  const std::vector<Vec3d> bp = r.vec3("/events/broken_bonds/position", bs.size());
  // The events the checkpoint was written with (a later, uncommitted checkpoint may have added some).
  const auto events = [&](const char* name, std::size_t have) -> std::size_t {
    if (H5Aexists_by_name(f, C.c_str(), name, H5P_DEFAULT) <= 0) return have;
    const auto n = static_cast<std::size_t>(r.attr<std::uint64_t>(C, name));
    if (n > have) r.fail(C, std::string("attribute ") + name + " = " + std::to_string(n) + " exceeds the " + std::to_string(have) + " events stored");
    return n;
  };
  const std::size_t nb = events("broken_events", bs.size());
  for (std::size_t k = 0; k < nb; ++k) cp.log.broken.push_back({bs[k], bt[k], bb[k], bm[k], bp[k]});
  const std::vector<std::uint64_t> rs = r.read<std::uint64_t>("/events/removed_particles/step", 0);
  const std::vector<double> rt = r.read<double>("/events/removed_particles/time", 0, rs.size());
  const std::vector<std::uint32_t> rp = r.read<std::uint32_t>("/events/removed_particles/particle", 0, rs.size());
  const std::vector<Vec3d> rx = r.vec3("/events/removed_particles/position", rs.size());
  const std::size_t nr = events("removed_events", rs.size());
  for (std::size_t k = 0; k < nr; ++k) cp.log.removed.push_back({rs[k], rt[k], rp[k], rx[k]});

  const auto rows = r.attr<std::uint64_t>(C, "history_rows");
  cp.history = makeHistoryTable(w);
  // The column list as written (files from before it was stored: the mechanics columns).
  if (const std::string names = r.stringAttr("/history", "columns"); !names.empty()) {
    const auto split = [](const std::string& t) {
      std::vector<std::string> v;
      std::string cur;
      for (char ch : t) {
        if (ch == '\n') v.push_back(cur), cur.clear();
        else cur += ch;
      }
      v.push_back(cur);
      return v;
    };
    const std::vector<std::string> n = split(names), u = split(r.stringAttr("/history", "column_units"));
    const std::string integer = r.stringAttr("/history", "column_integer");
    if (u.size() != n.size() || integer.size() != n.size())
      r.fail("/history", "attributes columns, column_units and column_integer disagree in length");
    cp.history = HistoryTable{};
    for (std::size_t c = 0; c < n.size(); ++c) cp.history.add(n[c], u[c], integer[c] == '1');
  }
  if (r.exists(C + "/transport")) {
    const std::string T = C + "/transport";
    TransportState t;
    t.time = r.attr<double>(T, "time");
    t.step = r.attr<std::uint64_t>(T, "step");
    t.heatIn = r.attr<double>(T, "heat_in");
    t.sensible = r.attr<double>(T, "sensible");
    t.latent = r.attr<double>(T, "latent");
    t.reaction = r.attr<double>(T, "reaction");
    t.evaporated = r.attr<double>(T, "evaporated");
    t.volatiles = r.attr<double>(T, "volatiles");
    t.lastLimit = r.attr<double>(T, "last_limit");
    t.surfaceBroken = r.attr<std::uint64_t>(T, "surface_broken");
    t.surfaceTime = r.attr<double>(T, "surface_time");
    t.temperature = r.read<double>(T + "/temperature", 0, n);
    t.moisture = r.read<double>(T + "/moisture_mass", 0, n);
    t.biomass = r.read<double>(T + "/biomass_mass", 0, n);
    t.charMass = r.read<double>(T + "/char_mass", 0, n);
    t.porosity = r.read<double>(T + "/porosity", 0, n);
    t.radius = r.read<double>(T + "/radius", 0, n);
    t.externalArea = r.read<double>(T + "/external_area", 0, n);
    t.area0 = r.read<double>(T + "/area0", 0, n);
    t.bondRadius = r.read<double>(T + "/bond_radius", 0, m);
    t.bondLength = r.read<double>(T + "/bond_length", 0, m);
    t.bondIntact = r.read<std::uint8_t>(T + "/bond_intact", 0, m);
    if (r.exists(T + "/char_onset_time")) t.charOnset = r.read<double>(T + "/char_onset_time", 0, n);
    t.pair = b.pair;  // the transport's bonds are the mechanics' (same order)
    cp.transport = std::move(t);
  }
  for (std::size_t c = 0; c < cp.history.names.size(); ++c)
    cp.history.columns[c] = r.read<double>("/history/" + cp.history.names[c], 0, rows);
  // Files with two checkpoint slots carry a checksum of the state; a mismatch is a checkpoint
  // written only in part (the process killed while writing it, or the file damaged).
  if (H5Aexists_by_name(f, C.c_str(), "checksum", H5P_DEFAULT) > 0) {
    const std::string want = r.stringAttr(C, "checksum");
    const std::string got = checkpointChecksum(cp.state, cp.transport ? &*cp.transport : nullptr);
    if (want != got)
      r.fail(C, "checksum of the saved state does not match its attribute checksum (a checkpoint written only in "
                "part, or a damaged file); cannot restart from it");
  }
  return cp;
}

}  // namespace pbpm
