#include <hdf5.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/sha256.h"
#include "solver/io/results_h5.h"
#include "solver/conversion/transport_fields.h"
#include "solver/io/results_h5_detail.h"

// Checkpoints of the results file (docs/results.md "/checkpoint"): two slots with a checksum,
// written by ResultsWriter::checkpoint and read back for --restart by readCheckpoint.
namespace pbpm {

using namespace results_detail;
namespace fs = std::filesystem;

namespace {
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
    forEachTransportScalarMember([&](const char*, auto member, bool optional) {
      if (!optional || t->*member != 0) one(t->*member);
    });
    forEachTransportFieldMember([&](const char*, const char*, auto member, FieldOn, bool) { add(t->*member); });
  }
  return h.hex();
}

}  // namespace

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
      put(hist, h.names[c], v, h.units[c].c_str());
    } else {
      put(hist, h.names[c], h.columns[c], h.units[c].c_str());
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
    put(e, "step", step, "1");
    put(e, "time", time, "s");
    put(e, "bond", bond, "1");
    put(e, "mode", mode, "1");
    put(e, "position", pos, "m");
  }
  {
    Hid e = group(f, "events/removed_particles");
    std::vector<std::uint64_t> step;
    std::vector<double> time;
    std::vector<std::uint32_t> particle;
    std::vector<Vec3d> pos;
    for (const RemovalEvent& r : log.removed)
      step.push_back(r.step), time.push_back(r.time), particle.push_back(r.particle), pos.push_back(r.position);
    put(e, "step", step, "1");
    put(e, "time", time, "s");
    put(e, "particle", particle, "1");
    put(e, "position", pos, "m");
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
  put(p, "position", q.position, "m");
  put(p, "velocity", q.velocity, "m/s");
  put(p, "angular_velocity", q.angularVelocity, "rad/s");
  put(p, "force", q.force, "N");
  put(p, "torque", q.torque, "N m");
  put(p, "radius", q.radius, "m");
  put(p, "mass", q.mass, "kg");
  put(p, "inertia", q.inertia, "kg m^2");
  put(p, "material", q.material, "1");
  put(p, "flags", q.flags, "1");
  const BondArrays<double>& b = s.bonds;
  Hid bg = group(c, "bonds");
  put(bg, "pair", b.pair);
  put(bg, "radius", b.radius, "m");
  put(bg, "rest_length", b.restLength, "m");
  put(bg, "material", b.material, "1");
  put(bg, "shear_force", b.shearForce, "N");
  put(bg, "bending_moment", b.bendingMoment, "N m");
  put(bg, "torsion_moment", b.torsionMoment, "N m");
  put(bg, "status", b.status, "1");
  Hid wg = group(c, "walls");
  std::vector<Vec3d> point, normal, velocity;
  for (const auto& w : s.walls.plane) point.push_back(w.point), normal.push_back(w.normal), velocity.push_back(w.velocity);
  put(wg, "point", point, "m");
  put(wg, "normal", normal, "1");
  put(wg, "velocity", velocity, "m/s");
  put(wg, "material", s.walls.material, "1");
  put(c, "wall_shear", s.wallShear, "m");
  Hid cg = group(c, "contacts");
  put(cg, "pair", s.contacts.pair);
  put(cg, "shear", s.contacts.shear, "m");
  if (t) {
    Hid tg = group(c, "transport");
    forEachTransportScalarMember([&](const char* name, auto member, bool) {
      scalarAttr<std::decay_t<decltype(t->*member)>>(tg, name, t->*member);
    });
    forEachTransportFieldMember([&](const char* name, const char* unit, auto member, FieldOn, bool optional) {
      if (!(optional && (t->*member).empty())) put(tg, name, t->*member, unit);
      else if (H5Lexists(tg, name, H5P_DEFAULT) > 0) H5Ldelete(tg, name, H5P_DEFAULT);  // the slot's earlier one
    });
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
  if (cp.precision != "double" && cp.precision != "float" && cp.precision != "mixed")
    r.fail(C, "attribute precision is '" + cp.precision + "'; expected 'double', 'mixed' or 'float'");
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
    forEachTransportScalarMember([&](const char* name, auto member, bool optional) {
      if (optional && H5Aexists_by_name(f, T.c_str(), name, H5P_DEFAULT) <= 0) return;  // an older file: 0
      t.*member = r.attr<std::decay_t<decltype(t.*member)>>(T, name);
    });
    forEachTransportFieldMember([&](const char* name, const char*, auto member, FieldOn on, bool optional) {
      const std::string d = T + "/" + name;
      if (optional && !r.exists(d)) return;
      t.*member = r.read<typename std::decay_t<decltype(t.*member)>::value_type>(d, 0, on == FieldOn::Particle ? n : m);
    });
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
