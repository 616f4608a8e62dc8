// The results file (docs/results.md): creation, snapshots, finish. Checkpoints and --restart are
// in results_checkpoint.cpp, the HDF5 plumbing both use in results_h5_detail.h.
#include "solver/io/results_h5.h"

#include <hdf5.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/error.h"
#include "solver/io/results_h5_detail.h"

namespace pbpm {

static_assert(sizeof(Vec3d) == 3 * sizeof(double), "Vec3d is written as N x 3 float64");
static_assert(sizeof(ParticlePair) == 2 * sizeof(std::uint32_t), "ParticlePair is written as M x 2 uint32");

using namespace results_detail;

std::vector<std::string> optionalSnapshotFields(bool mechanics, const std::vector<std::string>& extra) {
  std::vector<std::string> f;
  if (mechanics)
    f = {"velocity", "angular_velocity", "force", "torque", "rest_length", "status", "shear_force", "bending_moment",
         "torsion_moment"};
  f.insert(f.end(), extra.begin(), extra.end());
  return f;
}

namespace {

// Every dataset of group `g` (name, columns, stored size, integer or real), in name order.
std::vector<SnapshotField> datasetsOf(hid_t g) {
  std::vector<std::string> names;
  H5Literate(
      g, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
        static_cast<std::vector<std::string>*>(out)->push_back(name);
        return 0;
      },
      &names);
  std::vector<SnapshotField> out;
  for (const std::string& n : names) {
    Hid d(H5Dopen2(g, n.c_str(), H5P_DEFAULT), H5Dclose);
    if (d < 0) continue;
    Hid space(H5Dget_space(d), H5Sclose), type(H5Dget_type(d), H5Tclose);
    hsize_t dims[2] = {0, 0};
    const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
    out.push_back({n, rank == 2 ? int(dims[1]) : 0, int(H5Tget_size(type)), H5Tget_class(type) == H5T_INTEGER});
  }
  return out;
}

SnapshotInfo describeSnapshot(hid_t file, std::size_t index, std::uint64_t step, double time, const std::string& group) {
  SnapshotInfo info{index, step, time, {}, {}};
  Hid p(wcheck(H5Gopen2(file, (group + "/particles").c_str(), H5P_DEFAULT), "open " + group + "/particles"), H5Gclose);
  info.particle = datasetsOf(p);
  Hid b(wcheck(H5Gopen2(file, (group + "/bonds").c_str(), H5P_DEFAULT), "open " + group + "/bonds"), H5Gclose);
  info.bond = datasetsOf(b);
  return info;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
// Writer

ResultsWriter::ResultsWriter(const std::string& path, const ResultsInfo& info, const State<double>& s)
    : path_(path), precision_(info.precision), mechanicsFields_(info.mechanicsFields), fields_(info.snapshotFields),
      float_(info.snapshotFloat), deflate_(info.snapshotCompression) {
  if (precision_ != "double" && precision_ != "float" && precision_ != "mixed")
    throw std::logic_error("ResultsWriter: precision '" + precision_ + "'; expected double, mixed or float");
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
  putStored(topo, "bond_pair", pair.data(), s.bonds.size(), 2, "1", Storage{});
  putStored(topo, "polyvertex", poly, "1", Storage{});
  group(f, "snapshots");
}

ResultsWriter::~ResultsWriter() {
  if (file_ >= 0) H5Fclose(file_);
}

bool snapshotFieldWanted(const std::optional<std::vector<std::string>>& selection, const std::string& name) {
  return !selection || std::find(selection->begin(), selection->end(), name) != selection->end();
}

bool ResultsWriter::wants(const std::string& name) const { return snapshotFieldWanted(fields_, name); }

void ResultsWriter::requireKnownFields(const std::vector<std::string>& extra) const {
  if (!fields_) return;
  const std::vector<std::string> known = optionalSnapshotFields(mechanicsFields_, extra);
  for (const std::string& n : *fields_)
    if (std::find(known.begin(), known.end(), n) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError("output.snapshot_fields: '" + n + "' is not a snapshot field of this run; expected some of: " + list +
                       " (position, radius, mass, flags and the bonds' radius and broken flag are always written)");
    }
}

void ResultsWriter::snapshot(const State<double>& s, const std::vector<FieldRef>& particleFields,
                             const std::vector<FieldRef>& bondFields) {
  const std::size_t index = snapshots_.size();
  const std::string name = snapshotName(index);
  Hid g = group(file_, name);
  scalarAttr<double>(g, "time", s.time);
  scalarAttr<std::uint64_t>(g, "step", s.step);
  const Storage st{float_, deflate_};
  Hid p = group(g, "particles");
  const ParticleArrays<double>& q = s.particles;
  putStored(p, "position", q.position, "m", st);
  putStored(p, "radius", q.radius, "m", st);
  putStored(p, "mass", q.mass, "kg", st);
  putStored(p, "flags", q.flags, "1", st);
  const auto opt = [&](hid_t loc, const char* field, const auto& data, const char* units) {
    if (mechanicsFields_ && wants(field)) putStored(loc, field, data, units, st);
  };
  opt(p, "velocity", q.velocity, "m/s");
  opt(p, "angular_velocity", q.angularVelocity, "rad/s");
  opt(p, "force", q.force, "N");
  opt(p, "torque", q.torque, "N m");
  Hid b = group(g, "bonds");
  putStored(b, "radius", s.bonds.radius, "m", st);
  putStored(b, "broken", brokenFlags(s.bonds.status), "1", st);
  opt(b, "rest_length", s.bonds.restLength, "m");
  opt(b, "status", s.bonds.status, "1");
  opt(b, "shear_force", s.bonds.shearForce, "N");
  opt(b, "bending_moment", s.bonds.bendingMoment, "N m");
  opt(b, "torsion_moment", s.bonds.torsionMoment, "N m");
  std::vector<Vec3d> wallPoint;
  for (const auto& w : s.walls.plane) wallPoint.push_back(w.point);
  Hid w = group(g, "walls");
  putStored(w, "point", wallPoint, "m", Storage{});  // float64 always
  for (const FieldRef& f : particleFields)
    if (wants(f.name)) putStored(p, f.name, *f.data, f.unit.c_str(), st);
  for (const FieldRef& f : bondFields)
    if (wants(f.name)) putStored(b, f.name, *f.data, f.unit.c_str(), st);
  snapshots_.push_back(describeSnapshot(file_, index, s.step, s.time, name));
}

void ResultsWriter::copySnapshots(const std::string& from, std::uint64_t maxStep,
                                  const std::function<bool(std::uint64_t, double)>& keep) {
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
    snapshots_.push_back(describeSnapshot(file_, snapshots_.size(), step, time, to));
  }
}

void ResultsWriter::finish(bool complete, const std::string& stopReason) {
  scalarAttr<std::int64_t>(file_, "complete", complete ? 1 : 0);
  stringAttr(file_, "stop_reason", stopReason);
  const hid_t f = file_;
  file_ = -1;
  wcheck(H5Fclose(f), "close " + path_);
}

}  // namespace pbpm
