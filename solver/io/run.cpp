#include "solver/io/run.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <type_traits>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/sha256.h"
#include "analysis/fragments.h"
#include "analysis/model_state.h"
#include "solver/contact_forces.h"
#include "solver/io/coupled.h"
#include "solver/io/results_h5.h"
#include "solver/io/run_thermal.h"
#include "solver/io/run_util.h"
#include "solver/io/scene_toml.h"
#include "solver/state_convert.h"
#include "structure/structure_io.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;

using runutil::due;
using runutil::fmt;
using runutil::commitResults;
using runutil::continueOutputs;

template <class T>
std::string stopReason(const RunConfig& c, const Simulation<T>& sim, CoupledTransport<T>* coupled) {
  const StopCriteria& s = c.stop;
  const double dt = sim.dt();
  if (s.endTime > 0 && s.endTime - sim.time() <= 1e-9 * dt) return "end_time";
  if (s.maxSteps && sim.stepCount() >= s.maxSteps) return "max_steps";
  const std::size_t bonds = sim.state().bonds.size();
  if (s.brokenBondFraction > 0 && bonds &&
      double(sim.breakEvents().size()) >= s.brokenBondFraction * double(bonds))
    return "broken_bond_fraction";
  if (s.kineticEnergyBelow > 0 && sim.time() >= s.kineticEnergyAfter && sim.lastStep().kineticEnergy < s.kineticEnergyBelow)
    return "kinetic_energy";
  if (coupled && s.biomassFractionBelow > 0 && sim.stepCount() % coupled->substeps() == 0 &&
      coupled->conversionDone(s.biomassFractionBelow))
    return "biomass_fraction_below";
  return "";
}

// Fragments of the current state (analysis/fragments.h): components of the intact-bond graph,
// weighted by the current particle masses (the transport's in coupled runs, else the mechanics').
template <class T>
Fragments fragmentsOf(const Simulation<T>& sim, CoupledTransport<T>* coupled) {
  const State<T>& s = sim.state();
  const ParticleArrays<T>& p = s.particles;
  std::vector<double> mass(p.size());
  if (coupled) {
    const TransportState& t = coupled->particles();
    for (std::size_t k = 0; k < p.size(); ++k) mass[k] = t.moisture[k] + t.biomass[k] + t.charMass[k];
  } else {
    for (std::size_t k = 0; k < p.size(); ++k) mass[k] = double(p.mass[k]);
  }
  return findFragments(
      p.size(), s.bonds.pair, [&](std::size_t b) { return s.bonds.status[b] == kBondIntact; },
      [&](std::size_t k) { return p.active(k); }, mass.data());
}

// The contact statistics of Sect. 3.4 (host state current): the fraction of active particles whose
// particle-particle contact forces sum to at least `significant` N, and the mean number of broken
// bonds of those particles and of the others (NaN for an empty group).
// The particles' contact forces (solver/contact_forces.h) of the current step, computed once per step
// for the history row and the snapshot that may both want them.
struct ContactForceCache {
  std::uint64_t step = std::numeric_limits<std::uint64_t>::max();
  std::vector<double> force;
  template <class T>
  const std::vector<double>& at(const Simulation<T>& sim) {  // host state current
    if (step != sim.stepCount()) force = particleContactForces(sim.state(), sim.tables()), step = sim.stepCount();
    return force;
  }
};

template <class T>
std::array<double, 3> contactStats(const Simulation<T>& sim, double significant, const std::vector<double>& f) {
  const State<T>& s = sim.state();
  const ParticleArrays<T>& p = s.particles;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint32_t> broken(p.size(), 0);
  for (std::size_t b = 0; b < s.bonds.size(); ++b)
    if (s.bonds.status[b] != kBondIntact) ++broken[s.bonds.pair[b].i], ++broken[s.bonds.pair[b].j];
  double n[2] = {0, 0}, sum[2] = {0, 0};
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!p.active(k)) continue;
    const int g = f[k] >= significant ? 0 : 1;
    n[g] += 1, sum[g] += broken[k];
  }
  return {n[0] + n[1] > 0 ? n[0] / (n[0] + n[1]) : nan, n[0] > 0 ? sum[0] / n[0] : nan, n[1] > 0 ? sum[1] / n[1] : nan};
}

// The threshold of contactStats: output.significant_contact_force, or 1 % of the mean bond's
// normal breaking force sigma_b pi R_b^2 of the scene.
inline double significantContactForce(const RunConfig& cfg) {
  if (cfg.output.significantContactForce > 0) return cfg.output.significantContactForce;
  const Scene& sc = cfg.scene;
  double sum = 0;
  for (const BondSpec& b : sc.bonds) sum += sc.bondMaterials[b.material].normalStrength * 3.14159265358979323846 * b.radius * b.radius;
  return sc.bonds.empty() ? 0.0 : 0.01 * sum / double(sc.bonds.size());
}

template <class T>
void record(HistoryTable& h, Simulation<T>& sim, bool elastic, CoupledTransport<T>* coupled, double significant,
            ContactForceCache& contacts) {
  sim.syncForRecord();  // all a row reads: not the bond loads
  const StepStats& st = sim.lastStep();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Energies e = elastic ? sim.energies() : Energies{nan, nan, nan, nan};
  const ParticleArrays<T>& p = sim.state().particles;
  double maxF = 0, maxT = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (!p.active(k)) continue;
    maxF = std::max(maxF, double(norm(p.force[k])));
    maxT = std::max(maxT, double(norm(p.torque[k])));
  }
  std::vector<double> row = {sim.time(),
                             double(sim.stepCount()),
                             st.kineticEnergy,
                             st.rotationalEnergy,
                             e.bond,
                             e.contact,
                             st.kineticEnergy + e.bond + e.contact,
                             sim.runLog().energyBudget,
                             double(sim.breakEvents().size()),
                             double(sim.removalEvents().size()),
                             maxF,
                             maxT};
  const Fragments fr = fragmentsOf(sim, coupled);
  row.insert(row.end(), {double(fr.count()), fr.largestFraction()});
  for (const Vec3d& f : sim.wallForces()) row.insert(row.end(), {f.x, f.y, f.z});
  for (std::size_t w = 0; w < sim.state().walls.size(); ++w) {  // along the wall's own normal since t = 0
    const WallPlane<T>& plane = sim.state().walls.plane[w];
    const Vec3d now{double(plane.point.x), double(plane.point.y), double(plane.point.z)};
    const Vec3d n{double(plane.normal.x), double(plane.normal.y), double(plane.normal.z)};
    row.push_back(dot(now - sim.scene().walls[w].point, n));
  }
  const std::array<double, 3> cs = contactStats(sim, significant, contacts.at(sim));
  row.insert(row.end(), cs.begin(), cs.end());
  if (coupled) coupled->appendRow(row);
  if (row.size() != h.columns.size()) throw std::logic_error("history row has the wrong number of columns");
  for (std::size_t c = 0; c < row.size(); ++c) h.columns[c].push_back(row[c]);
}

// The part of a resolved scene that decides the dynamics: everything but the title, the end time,
// the stop criteria and the outputs (which a restart may change to extend a run).
std::vector<std::string> dynamicsPart(const std::string& resolved) {
  std::vector<std::string> out;
  std::istringstream in(resolved);
  std::string section;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '[') section = line;
    if (section == "[stop]" || section == "[output]") continue;
    if (line.rfind("title = ", 0) == 0 || (section == "[time]" && line.rfind("end_time = ", 0) == 0)) continue;
    out.push_back(line);
  }
  return out;
}

// The state as the results writer takes it: double as it is, float converted (exactly) into `buffer`.
template <class T>
const State<double>& inDouble(const State<T>& s, State<double>& buffer) {
  if constexpr (std::is_same_v<T, double>) {
    return s;
  } else {
    buffer = convertState<double>(s);
    return buffer;
  }
}

}  // namespace

std::string RunSummary::summaryText() const {
  std::ostringstream o;
  if (transport) {
    o << "bpm-run: stopped (" << stopReason << ") at transport step " << totalSteps << ", t = " << fmt("%.6g", simulatedTime)
      << " s; " << steps << " steps in this run, dt = " << fmt("%.4g", transportDt) << " s (stability limit "
      << fmt("%.4g", transportLimit) << " s)\n";
    o << "  wall time " << fmt("%.3f", wallSeconds) << " s (" << particles << " particles, " << bonds
      << " bonds; transport only, " << backend << " backend, double precision)\n";
    o << "  mass ratio m/m0 " << fmt("%.6g", massRatio) << "; energy balance: heat in " << fmt("%.6g", heatIn)
      << " J, residual (in - sensible - latent - reaction) " << fmt("%.3g", energyResidual) << " of it\n";
    return o.str();
  }
  o << "bpm-run: stopped (" << stopReason << ") at step " << totalSteps << ", t = " << fmt("%.6g", simulatedTime)
    << " s; " << steps << " steps in this run, dt = " << fmt("%.4g", dt) << " s (critical estimate "
    << fmt("%.4g", criticalDt) << " s)\n";
  o << "  wall time " << fmt("%.3f", wallSeconds) << " s";
  if (bonds) o << ", " << fmt("%.2f", nsPerBondStep) << " ns per bond-step";
  o << " (" << particles << " particles, " << bonds << " bonds; " << backend << " backend, " << precision
    << " precision)\n";
  if (!energyWarning.empty()) o << "  WARNING: " << energyWarning << "\n";
  o << "  broken bonds " << brokenBonds << " of " << bonds;
  if (bonds) o << " (" << fmt("%.3g", 100.0 * double(brokenBonds) / double(bonds)) << " %)";
  o << ", removed particles " << removedParticles << "\n";
  o << "  wall time in mechanical steps " << fmt("%.3f", mechanicsSeconds) << " s (" << neighbourBuilds
    << " neighbour-list builds)";
  if (transportDt > 0) o << ", in transport steps " << fmt("%.3f", transportSeconds) << " s";
  o << "\n";
  if (transportDt > 0)
    o << "  transport every " << fmt("%.0f", transportDt / dt) << " steps (dt " << fmt("%.4g", transportDt) << " s, limit "
      << fmt("%.4g", transportLimit) << " s): mass ratio " << fmt("%.6g", massRatio) << ", energy residual "
      << fmt("%.3g", energyResidual) << " of the heat in " << fmt("%.6g", heatIn) << " J; " << surfaceUpdates
      << " surface updates (" << fmt("%.2f", surfaceSeconds) << " s)";
  if (transportDt > 0 && transportSplitSteps > 0)
    o << "; " << transportSplitSteps << " transport steps in sub-steps (the local limit fell below the step)";
  if (transportDt > 0)
    o << "\n"
      << "  breakages within 0.5 s after their bond's char onset (X_C >= 0.1): " << breakagesWithinHalfSecondOfCharOnset
      << " of " << breakagesByLoad << ", before any onset: " << breakagesBeforeCharOnset << "\n";
  if (!std::isfinite(energyStart) || !std::isfinite(energyEnd)) {
    o << "  energy balance of the mechanics: not recorded (output.elastic_energy = false)\n";
    return o.str();
  }
  o << "  energy balance: start " << fmt("%.6g", energyStart) << " J, end " << fmt("%.6g", energyEnd)
    << " J, work put in <= " << fmt("%.6g", workBound) << " J; dissipated or released by breakage >= "
    << fmt("%.6g", energyStart + workBound - energyEnd) << " J (relative change of the total "
    << fmt("%.3g", energyStart != 0 ? energyEnd / energyStart - 1 : 0.0) << ")\n";
  return o.str();
}

namespace {

constexpr double kMaxPlannedSteps = 1e10;  // ~a month of a 0.3 ms GPU step

// The run itself, for the chosen real type T (runScene has read and checked the inputs).
template <class T>
RunSummary runWith(const RunOptions& opt, const RunConfig& cfg, std::optional<Checkpoint>& cp,
                   const std::string& precision, BackendFactory<T> backend) {
  std::optional<Simulation<T>> simHolder;
  try {
    simHolder.emplace(cfg.scene, backend);
  } catch (const InputError& e) {
    // Simulation's own message (the limit and how it was estimated), in the scene file's terms.
    std::string m = e.what();
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"scene: timestep.dt", cfg.sceneFile + ": time.dt"},
                                   {"timestep.allowAboveCritical", "time.allow_above_critical = true"}})
      if (const auto at = m.find(from); at != std::string::npos) m.replace(at, from.size(), to);
    throw InputError(m);
  }
  Simulation<T>& sim = *simHolder;
  // A step that can never reach the end (dt = 1e-300: a run that never ends while its history
  // grows by ~100 MB/s) is refused unless a step limit bounds it.
  if (cfg.stop.endTime > 0 && cfg.stop.maxSteps == 0 && cfg.stop.endTime / sim.dt() > kMaxPlannedSteps) {
    char b[240];
    std::snprintf(b, sizeof b, ": time.dt = %.4g s gives %.3g steps to time.end_time = %.4g s; expected at most %.0e "
                  "(a larger dt or dt_fraction_of_critical, or stop.max_steps)", double(sim.dt()), cfg.stop.endTime / sim.dt(),
                  cfg.stop.endTime, kMaxPlannedSteps);
    throw InputError(cfg.sceneFile + b);
  }
  HistoryTable history = makeHistoryTable(cfg.scene.walls.size());
  std::optional<CoupledTransport<T>> coupled;
  if (cfg.scene.thermal.thermal) {
    coupled.emplace(cfg, sim, opt, cp ? &*cp : nullptr);
    addTransportColumns(history);
  }
  CoupledTransport<T>* const ct = coupled ? &*coupled : nullptr;
  std::vector<double> fragmentField;  // the snapshot's per-particle fragment id (-1: removed)
  ContactForceCache contactForces;    // and its particle-particle contact force sum (N)
  std::vector<double> none;
  // The fields not wanted (output.snapshot_fields) are listed (their names known to the writer),
  // not computed; compute = false lists them all without computing any (the names alone).
  const auto fields = [&](bool compute = true) {
    const auto wanted = [&](const char* name) { return compute && snapshotFieldWanted(cfg.output.snapshotFields, name); };
    std::vector<FieldRef> f = ct ? ct->snapshotFields() : std::vector<FieldRef>{};
    if (wanted("fragment")) {
      const Fragments fr = fragmentsOf(sim, ct);
      fragmentField.resize(fr.id.size());
      for (std::size_t k = 0; k < fr.id.size(); ++k) fragmentField[k] = fr.id[k] == kNoFragment ? -1.0 : double(fr.id[k]);
    }
    f.push_back({"fragment", "1", &fragmentField});
    f.push_back({"contact_force", "N", wanted("contact_force") ? &contactForces.at(sim) : &none});
    return f;
  };
  const auto transportState = [&]() -> const TransportState* { return ct ? ct->state() : nullptr; };
  if (cp) {
    State<T> saved = convertState<T>(cp->state);  // float: exact (it was written from float)
    const State<T>& now = sim.state();
    if (saved.particles.size() != now.particles.size() || saved.bonds.size() != now.bonds.size() ||
        saved.walls.size() != now.walls.size())
      throw InputError("--restart '" + opt.restart + "': its checkpoint has " + std::to_string(saved.particles.size()) +
                       " particles, " + std::to_string(saved.bonds.size()) + " bonds and " +
                       std::to_string(saved.walls.size()) + " walls; the scene has " +
                       std::to_string(now.particles.size()) + ", " + std::to_string(now.bonds.size()) + " and " +
                       std::to_string(now.walls.size()));
    saved.walls.name = now.walls.name;
    sim.restore(saved, cp->log);
    history = cp->history;
  }

  ResultsInfo info;
  info.scene = resolvedSceneToml(cfg);
  info.sceneFile = cfg.sceneFile;
  info.structureFile = cfg.structure.file;
  info.backend = sim.backendName();
  info.restartedFrom = opt.restart;
  info.snapshotFields = cfg.output.snapshotFields;
  info.snapshotFloat = cfg.output.snapshotFloat;
  info.snapshotCompression = cfg.output.snapshotCompression;
  info.precision = precision;
  const fs::path outPath(opt.out);
  AtomicOutput h5(outPath);
  std::optional<ResultsWriter> writer;
  State<double> buffer;  // float runs: the state in double for the writer
  writer.emplace(h5.tmp().string(), info, inDouble(sim.state(), buffer));
  {  // output.snapshot_fields must name fields this run has, checked before the first step
    std::vector<std::string> names;
    for (const FieldRef& f : fields(false)) names.push_back(f.name);
    writer->requireKnownFields(names);
  }
  const bool elastic = cfg.output.elasticEnergy;
  const double fSignificant = significantContactForce(cfg);
  const OutputSettings& out = cfg.output;
  if (cp) {
    continueOutputs(out, sim.dt(), sim.stepCount(), sim.time(), history, *writer, opt.restart);
  } else {
    record(history, sim, elastic, ct, fSignificant, contactForces);
    writer->snapshot(inDouble(sim.state(), buffer), fields());
  }

  RunSummary sum;
  sum.dt = sim.dt();
  sum.criticalDt = sim.timestepEstimate().critical;
  const std::uint64_t step0 = sim.stepCount();
  std::uint64_t planned = std::numeric_limits<std::uint64_t>::max();
  if (cfg.stop.endTime > 0)
    planned = static_cast<std::uint64_t>(std::max(0.0, std::ceil((cfg.stop.endTime - sim.time()) / sim.dt() - 1e-9)));
  if (cfg.stop.maxSteps) planned = std::min(planned, cfg.stop.maxSteps > step0 ? cfg.stop.maxSteps - step0 : 0);

  Progress progress("bpm-run", opt.quiet);
  progress.stage("steps", planned);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto lastCheckpoint = t0;
  std::string reason = stopReason(cfg, sim, ct);
  while (reason.empty()) {
    const double tPrev = sim.time();
    const auto s0 = Clock::now();
    sum.neighbourBuilds += sim.step().neighboursRebuilt;
    const auto s1 = Clock::now();
    sum.mechanicsSeconds += std::chrono::duration<double>(s1 - s0).count();
    if (ct) {
      ct->afterStep(sim);
      sum.transportSeconds += std::chrono::duration<double>(Clock::now() - s1).count();
    }
    progress.advance();
    if (sim.energyWarning().size() > sum.energyWarning.size()) {  // each warning said once, when first seen
      const std::string& all = sim.energyWarning();
      std::string added = all.substr(sum.energyWarning.size());
      if (added.starts_with("; ")) added.erase(0, 2);
      sum.energyWarning = all;
      std::fprintf(stderr, "\nbpm-run: warning: %s\n", added.c_str());
    }
    reason = Progress::cancelled() ? "interrupted" : stopReason(cfg, sim, ct);
    // A run that stops at the conversion criterion: its progress is the biomass converted so far
    // towards the criterion (else the ETA would count to the end time, e.g. 1000 s for ~20 s runs).
    if (ct && cfg.stop.biomassFractionBelow > 0 && cfg.stop.biomassFractionBelow < 1)
      progress.setFractionFloor((1.0 - ct->biomassFraction()) / (1.0 - cfg.stop.biomassFractionBelow));
    const std::uint64_t step = sim.stepCount();
    const double t = sim.time();
    if (!reason.empty() || due(out.historyEverySteps, out.historyEveryTime, step, t, tPrev))
      record(history, sim, elastic, ct, fSignificant, contactForces);
    if (!reason.empty() || due(out.snapshotEverySteps, out.snapshotEveryTime, step, t, tPrev)) {
      sim.syncToHost();
      writer->snapshot(inDouble(sim.state(), buffer), fields());
    }
    const auto now = Clock::now();
    if (reason.empty() &&
        ((out.checkpointEverySteps && step % out.checkpointEverySteps == 0) ||
         (out.checkpointEveryWallSeconds > 0 &&
          std::chrono::duration<double>(now - lastCheckpoint).count() >= out.checkpointEveryWallSeconds))) {
      sim.syncToHost();
      writer->checkpoint(inDouble(sim.state(), buffer), sim.runLog(), history, transportState());
      lastCheckpoint = Clock::now();
    }
  }
  progress.done();
  sum.wallSeconds = std::chrono::duration<double>(Clock::now() - t0).count();
  sim.syncToHost();
  writer->checkpoint(inDouble(sim.state(), buffer), sim.runLog(), history, transportState());
  writer->finish(reason != "interrupted", reason);
  const std::vector<SnapshotInfo> snaps = writer->snapshots();
  writer.reset();

  commitResults(h5, outPath, snaps, sim.state().particles.size(), sim.state().bonds.size(), history);

  sum.steps = sim.stepCount() - step0;
  sum.totalSteps = sim.stepCount();
  sum.simulatedTime = sim.time();
  sum.particles = sim.state().particles.size();
  sum.bonds = sim.state().bonds.size();
  sum.nsPerBondStep = sum.bonds && sum.steps ? sum.wallSeconds * 1e9 / (double(sum.steps) * double(sum.bonds)) : 0;
  sum.brokenBonds = sim.breakEvents().size();
  sum.removedParticles = sim.removalEvents().size();
  const auto& total = history.column("total_energy");
  const auto& budget = history.column("energy_budget");
  if (!total.empty()) {
    sum.energyStart = total.front();
    sum.energyEnd = total.back();
    sum.workBound = budget.back() - budget.front();
  }
  if (ct) {
    const TransportState& st = *ct->state();
    const TransportTotals tot = transportTotals(st);
    sum.transportDt = ct->dt();
    sum.transportLimit = ct->limit();
    sum.massRatio = tot.mass0 > 0 ? tot.mass / tot.mass0 : 1.0;
    sum.heatIn = st.heatIn;
    sum.energyResidual = st.heatIn != 0 ? (st.heatIn - st.sensible - st.latent - st.reaction) / st.heatIn : 0.0;
    std::vector<std::uint32_t> bond;
    std::vector<double> when;
    for (const BreakEvent& e : sim.breakEvents())
      if (e.mode != kBondParticleRemoved) bond.push_back(e.bond), when.push_back(e.time);
    const OnsetStatistic o = breakagesAfterCharOnset(st, bond, when, 0.5);
    sum.breakagesWithinHalfSecondOfCharOnset = o.withinWindow;
    sum.breakagesBeforeCharOnset = o.beforeOnset;
    sum.breakagesByLoad = o.breakages;
    sum.surfaceUpdates = ct->surfaceUpdates();
    sum.surfaceSeconds = ct->surfaceSeconds();
    sum.transportSplitSteps = ct->splitSteps();
  }
  sum.stopReason = reason;
  sum.backend = sim.backendName();
  sum.precision = precision;
  return sum;
}

}  // namespace

RunSummary runScene(const RunOptions& opt) {
  if (!opt.precision.empty() && opt.precision != "double" && opt.precision != "float" && opt.precision != "mixed")
    throw InputError("--precision '" + opt.precision + "': expected double, mixed or float");
  if (opt.out.empty()) throw InputError("--out: missing; expected the results file name (results.h5)");
  if (fs::path(opt.out).extension() != ".h5")
    throw InputError("--out '" + opt.out + "': expected a file name ending in .h5");
  requireWritableParent(opt.out, "--out");
  // No output (the results file or its sidecars) may replace an input.
  {
    const fs::path o = fs::weakly_canonical(opt.out), dir = o.parent_path(), stem = o.stem();
    for (const fs::path& w : {o, dir / (stem.string() + ".xdmf"), dir / (stem.string() + ".history.csv")})
      for (const auto& [what, in] : {std::pair<const char*, std::string>{"--scene", opt.scene}, {"--structure", opt.structure}})
        if (!in.empty() && fs::weakly_canonical(in) == w)
          throw InputError("--out '" + opt.out + "': would overwrite the " + what + " file '" + in +
                           "'; expected a new results file name");
    for (const char* ext : {".xdmf", ".history.csv"}) requireWritableParent(dir / (stem.string() + ext), "--out's sidecar");
  }

  std::optional<Checkpoint> cp;
  RunConfig cfg;
  if (!opt.restart.empty()) {
    if (fs::weakly_canonical(opt.restart) == fs::weakly_canonical(opt.out))
      throw InputError("--restart '" + opt.restart + "': expected a file other than --out");
    cp = readCheckpoint(opt.restart);
    if (!opt.precision.empty() && opt.precision != cp->precision)
      throw InputError("--precision " + opt.precision + ": --restart '" + opt.restart + "' ran in precision " +
                       cp->precision + "; a continued run keeps its precision (omit --precision, or give --precision " +
                       cp->precision + ")");
    cfg = opt.scene.empty() ? parseSceneText(cp->scene, opt.restart + " (its stored scene)") : parseSceneFile(opt.scene);
  } else {
    if (opt.scene.empty()) throw InputError("--scene: missing; expected a scene file (scene.toml)");
    cfg = parseSceneFile(opt.scene);
  }
  if (!opt.structure.empty()) {
    cfg.structure.used = true;
    cfg.structure.file = opt.structure;
  }
  if (cfg.structure.used) {
    const std::string& f = cfg.structure.file;
    if (f.empty())
      throw InputError(cfg.sceneFile + ": [structure] needs a structure file: give --structure or structure.file");
    std::error_code ec;
    // "results.h5:last" / "results.h5:12": a snapshot of a bpm-run results file (a devolatilized
    // pellet handed to a compression scene).
    std::string file = f, snap;
    if (const auto colon = f.rfind(':'); colon != std::string::npos && !fs::is_regular_file(f, ec)) {
      const std::string tail = f.substr(colon + 1);
      if (tail == "last" || (!tail.empty() && tail.find_first_not_of("0123456789") == std::string::npos))
        file = f.substr(0, colon), snap = tail;
    }
    if (!fs::is_regular_file(file, ec))
      throw InputError("structure file '" + file + "' does not exist (--structure / structure.file" +
                       (snap.empty() ? std::string(")") : std::string("; ':" + snap + "' names its snapshot)")));
    if (!cfg.scene.particles.empty())
      throw InputError(cfg.sceneFile + ": --structure '" + f +
                       "' given, but the scene has its own [[particle]]/[[block]] particles; expected one source");
    if (snap.empty()) {
      applyStructure(cfg, readStructure(file), sha256File(file));
    } else {
      const ModelState m = readResultsState(file, snap);
      if (m.restLength.empty() && cfg.structure.restLength != "distance")
        throw InputError(file + ": snapshot " + m.snapshot + " has no bonds/rest_length; expected a full results "
                         "file, or structure.rest_length = \"distance\" (the bonds start force-free)");
      // Physical masses: the transport's species of a coupled run, else the mechanics' masses
      // without the mass scaling the run used (its stored scene says which).
      const double massScaling =
          m.scene.empty() ? 1.0 : parseSceneText(m.scene, file + " (its stored scene)").scene.timestep.massScaling;
      Structure s;
      std::vector<double> mass;
      std::vector<std::int64_t> renumber(m.radius.size(), -1);
      for (std::size_t k = 0; k < m.radius.size(); ++k) {
        if (!m.active[k]) continue;  // removed by the run
        renumber[k] = std::int64_t(s.radius.size());
        s.position.insert(s.position.end(), {m.position[3 * k], m.position[3 * k + 1], m.position[3 * k + 2]});
        s.radius.push_back(m.radius[k]);
        if (!m.speciesMass.empty()) mass.push_back(m.speciesMass[k]);
        else if (!m.mass.empty()) mass.push_back(m.mass[k] / massScaling);
      }
      for (std::size_t b = 0; b < m.intact.size(); ++b) {
        const std::int64_t i = renumber[m.pair[2 * b]], j = renumber[m.pair[2 * b + 1]];
        if (!m.intact[b] || i < 0 || j < 0) continue;  // broken bonds stay broken: not carried over
        s.pair.insert(s.pair.end(), {i, j});
        s.bondRadius.push_back(m.bondRadius[b]);
        s.bondLength0.push_back(m.restLength.empty() ? 0.0 : m.restLength[b]);
      }
      s.voxelSize = m.voxelSize;
      applyStructure(cfg, s, sha256File(file), mass);
    }
  }
  resolveScene(cfg);
  if (cp && !opt.scene.empty()) {
    const std::vector<std::string> now = dynamicsPart(resolvedSceneToml(cfg));
    const std::vector<std::string> then =
        dynamicsPart(resolvedSceneToml(parseSceneText(cp->scene, opt.restart + " (its stored scene)")));
    for (std::size_t k = 0; k < std::max(now.size(), then.size()); ++k) {
      const std::string a = k < now.size() ? now[k] : "(end)", b = k < then.size() ? then[k] : "(end)";
      if (a != b)
        throw InputError(opt.scene + ": differs from the scene of --restart '" + opt.restart + "': '" + a +
                         "' where it ran with '" + b + "'; a continued run may change only title, time.end_time, "
                         "[stop] and [output]");
    }
  }
  // A results file that cannot be written (disk full): exit 2 naming --out; its temporary is removed.
  try {
    if (cfg.scene.thermal.thermal && !cfg.scene.thermal.mechanics) return runTransport(opt, cfg, cp);
    const std::string precision = cp ? cp->precision : opt.precision.empty() ? "double" : opt.precision;
    if (precision == "float") return runWith<float>(opt, cfg, cp, precision, opt.backendFloat);
    cfg.scene.mixedPrecision = precision == "mixed";  // the double state with float bonds
    return runWith<double>(opt, cfg, cp, precision, opt.backend);
  } catch (const OutputError& e) {
    const std::string what = e.what();
    if (what.starts_with(opt.out)) throw;
    throw OutputError("--out '" + opt.out + "': " + what);
  }
}

}  // namespace pbpm
