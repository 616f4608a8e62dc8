// The results file (docs/results.md): creation, snapshots, finish. Checkpoints and --restart are
// in results_checkpoint.cpp, the HDF5 plumbing both use in results_h5_detail.h.
#include "solver/io/results_h5.h"

#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "common/error.h"
#include "solver/io/results_h5_detail.h"

namespace pbpm {

static_assert(sizeof(Vec3d) == 3 * sizeof(double), "Vec3d is written as N x 3 float64");
static_assert(sizeof(ParticlePair) == 2 * sizeof(std::uint32_t), "ParticlePair is written as M x 2 uint32");

using namespace results_detail;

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

void ResultsWriter::finish(bool complete, const std::string& stopReason) {
  scalarAttr<std::int64_t>(file_, "complete", complete ? 1 : 0);
  stringAttr(file_, "stop_reason", stopReason);
  const hid_t f = file_;
  file_ = -1;
  wcheck(H5Fclose(f), "close " + path_);
}

}  // namespace pbpm
