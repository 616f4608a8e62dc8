#include "solver/io/run_thermal.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/progress.h"
#include "solver/conversion/transport_fields.h"
#include "solver/io/run_util.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;
using runutil::due;
using runutil::fmt;
using runutil::commitResults;
using runutil::continueOutputs;

std::string stopReason(const StopCriteria& s, const TransportState& st, double dt, const TransportTotals& tot,
                       bool drying) {
  if (s.endTime > 0 && s.endTime - st.time <= 1e-9 * dt) return "end_time";
  if (s.maxSteps && st.step >= s.maxSteps) return "max_steps";
  // Without drying the moisture stays: only the biomass counts.
  if (s.biomassFractionBelow > 0 && (tot.moisture <= 0 || !drying) && tot.biomass < s.biomassFractionBelow * tot.biomass0)
    return "biomass_fraction_below";
  return "";
}

void record(HistoryTable& h, const TransportState& st, const TransportTotals& t, std::size_t core, double limit) {
  std::vector<double> row = {st.time, double(st.step)};
  appendTransportRow(row, st, t, core, limit);
  if (row.size() != h.columns.size()) throw std::logic_error("thermal history row has the wrong number of columns");
  for (std::size_t c = 0; c < row.size(); ++c) h.columns[c].push_back(row[c]);
}

void syncMechanicsView(State<double>& m, const TransportState& st, const TransportSnapshotFields& f) {
  m.time = st.time;
  m.step = st.step;
  m.particles.radius = st.radius;
  if (f.mass.size() == st.size()) m.particles.mass = f.mass;
  m.bonds.radius = st.bondRadius;
  m.bonds.restLength = st.bondLength;
  for (std::size_t b = 0; b < st.bonds(); ++b) m.bonds.status[b] = st.bondIntact[b] ? kBondIntact : kBondBrokeNormal;
}

}  // namespace

void appendTransportRow(std::vector<double>& row, const TransportState& st, const TransportTotals& t, std::size_t core,
                        double limit) {
  row.insert(row.end(), {t.mass0 > 0 ? t.mass / t.mass0 : 1.0, st.temperature.empty() ? 0.0 : st.temperature[core],
                         t.surfaceTemperature, t.meanTemperature, t.minTemperature, t.maxTemperature, t.moisture,
                         t.biomass, t.charMass, t.mass, st.heatIn, st.sensible, st.latent, st.reaction,
                         st.heatIn - st.sensible - st.latent - st.reaction, t.externalArea, t.volume, limit});
}

std::vector<FieldRef> TransportSnapshotFields::particle(const TransportState& st) {
  const std::size_t n = st.size();
  charFraction.resize(n);
  mass.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    mass[k] = st.moisture[k] + st.biomass[k] + st.charMass[k];
    charFraction[k] = mass[k] > 0 ? st.charMass[k] / mass[k] : 0.0;
  }
  return {{"temperature", "K", &st.temperature},    {"moisture_mass", "kg", &st.moisture},
          {"biomass_mass", "kg", &st.biomass},      {"char_mass", "kg", &st.charMass},
          {"char_fraction", "1", &charFraction},    {"porosity", "1", &st.porosity},
          {"external_area", "m^2", &st.externalArea}};
}

void restoreTransport(TransportState& st, const TransportState& saved, const std::string& where) {
  if (saved.size() != st.size() || saved.bonds() != st.bonds())
    throw InputError(where + ": its transport state has " + std::to_string(saved.size()) + " particles and " +
                     std::to_string(saved.bonds()) + " bonds; the scene has " + std::to_string(st.size()) + " and " +
                     std::to_string(st.bonds()));
  // every field and scalar a checkpoint carries (solver/conversion/transport_fields.h)
  forEachTransportFieldMember([&](const char*, const char*, auto member, FieldOn, bool) { st.*member = saved.*member; });
  forEachTransportScalarMember([&](const char*, auto member, bool) { st.*member = saved.*member; });
  if (st.charOnset.empty()) st.charOnset.assign(st.size(), -1.0);  // a file from before char_onset_time
}

double transportTimestep(const RunConfig& cfg, const TransportLimit& limit) {
  const ThermalSettings& t = cfg.scene.thermal;
  const bool noLimit = !(limit.dt < 1e299);  // no bond and no external area (or h = 0)
  if (t.dt <= 0 && noLimit)
    throw InputError(cfg.sceneFile + ": thermal.dt_fraction_of_limit: the scene has no bond and no external area to "
                     "estimate a transport limit from; expected thermal.dt (s)");
  const double dt = t.dt > 0 ? t.dt : t.dtFractionOfLimit * limit.dt;
  if (!(dt > 0) || !std::isfinite(dt))
    throw InputError(cfg.sceneFile + ": thermal.dt_fraction_of_limit: the scene has no bond and no external area to "
                     "estimate a transport limit from; expected thermal.dt (s)");
  if (dt > limit.dt && !t.allowAboveLimit) {
    std::ostringstream o;
    o.precision(4);
    o << cfg.sceneFile << ": thermal.dt = " << dt << " s is above the " << limit.describe()
      << ", which also covers the fully converted state; use thermal.dt <= " << limit.dt
      << " s (or thermal.dt_fraction_of_limit) or set thermal.allow_above_limit = true";
    throw InputError(o.str());
  }
  return dt;
}

RunSummary runTransport(const RunOptions& opt, const RunConfig& cfg, std::optional<Checkpoint>& cp) {
  if (cfg.scene.thermal.areaSource == AreaSource::Detect)
    throw InputError(cfg.sceneFile + ": thermal.external_area = \"detect\" is for coupled runs (physics.mechanics = "
                     "true); a transport-only scene takes 'structure' or 'sphere'");
  if (opt.backendName != "cpu" && !opt.transport)
    throw InputError("--backend " + opt.backendName + ": this build has no " + opt.backendName +
                     " transport pass; expected --backend cpu");
  if (!opt.precision.empty() && opt.precision != "double")
    throw InputError("--precision " + opt.precision + ": a scene without mechanics runs in double (its fields are "
                     "double whatever the mechanics' type); expected --precision double or none");
  const Scene& scene = cfg.scene;
  TransportState st = makeTransportState(scene);
  const TransportLimit limit = transportLimit(st, scene);  // from the initial state: the same on restart
  const double dt = transportTimestep(cfg, limit);
  HistoryTable history = makeThermalHistoryTable();
  if (cp) {
    if (!cp->transport)
      throw InputError("--restart '" + opt.restart + "': its checkpoint has no transport state; it was not written by a "
                       "scene without mechanics");
    restoreTransport(st, *cp->transport, "--restart '" + opt.restart + "'");
    history = cp->history;
  }
  const std::unique_ptr<TransportStepper> pass = (opt.transport ? opt.transport : &makeCpuTransport)(st, scene);
  const std::size_t core = coreParticle(st);

  ResultsInfo info;
  info.scene = resolvedSceneToml(cfg);
  info.sceneFile = cfg.sceneFile;
  info.structureFile = cfg.structure.file;
  info.backend = pass->name();
  info.restartedFrom = opt.restart;
  info.snapshotFields = cfg.output.snapshotFields;
  info.snapshotFloat = cfg.output.snapshotFloat;
  info.snapshotCompression = cfg.output.snapshotCompression;
  info.precision = "double";
  info.mechanicsFields = false;
  const fs::path outPath(opt.out);
  AtomicOutput h5(outPath);
  State<double> mech = makeState<double>(scene);
  TransportSnapshotFields fields;
  std::optional<ResultsWriter> writer;
  writer.emplace(h5.tmp().string(), info, mech);
  {  // output.snapshot_fields must name fields this run has, checked before the first step
    std::vector<std::string> names;
    for (const FieldRef& f : fields.particle(st)) names.push_back(f.name);
    writer->requireKnownFields(names);
  }
  const OutputSettings& out = cfg.output;
  if (!cp) st.lastLimit = limit.dt;
  const auto snapshot = [&] {
    pass->syncToHost();
    const std::vector<FieldRef> pf = fields.particle(st);
    syncMechanicsView(mech, st, fields);
    writer->snapshot(mech, pf);
  };
  const auto checkpoint = [&] {
    pass->syncToHost();
    syncMechanicsView(mech, st, fields);
    writer->checkpoint(mech, RunLog{}, history, &st);
  };
  if (cp) {
    continueOutputs(out, dt, st.step, st.time, history, *writer, opt.restart);
  } else {
    record(history, st, transportTotals(st), core, st.lastLimit);
    snapshot();
  }

  RunSummary sum;
  sum.transport = true;
  sum.transportDt = dt;
  sum.transportLimit = limit.dt;
  sum.dt = dt;
  sum.criticalDt = limit.dt;
  const std::uint64_t step0 = st.step;
  std::uint64_t planned = std::numeric_limits<std::uint64_t>::max();
  if (cfg.stop.endTime > 0)
    planned = static_cast<std::uint64_t>(std::max(0.0, std::ceil((cfg.stop.endTime - st.time) / dt - 1e-9)));
  if (cfg.stop.maxSteps) planned = std::min(planned, cfg.stop.maxSteps > step0 ? cfg.stop.maxSteps - step0 : 0);

  Progress progress("bpm-run", opt.quiet);
  progress.stage("transport steps", planned);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto lastCheckpoint = t0;
  const bool drying = scene.thermal.chemistry && scene.thermal.laws.drying.enabled;
  TransportTotals totals = transportTotals(st);
  std::string reason = stopReason(cfg.stop, st, dt, totals, drying);
  while (reason.empty()) {
    const double tPrev = st.time;
    const double lastLimit = st.lastLimit = pass->step(dt);
    if (lastLimit < dt * (1 - 1e-12) && !scene.thermal.allowAboveLimit) {
      std::ostringstream o;
      o.precision(4);
      o << "transport step " << st.step << " (t = " << st.time << " s): dt = " << dt
        << " s is above the local stability limit " << lastLimit
        << " s that the masses and areas now give (the estimate at the start was " << limit.dt
        << " s); rerun with a smaller thermal.dt";
      throw SimulationError(o.str());
    }
    progress.advance();
    // Totals need the host state (a download on the GPU): only when a record is due or the stop
    // criterion reads them.
    const bool recordDue = due(out.historyEverySteps, out.historyEveryTime, st.step, st.time, tPrev);
    const bool everyStep = cfg.stop.biomassFractionBelow > 0;
    if (recordDue || everyStep) {
      pass->syncToHost();
      totals = transportTotals(st);
    }
    reason = Progress::cancelled() ? "interrupted" : stopReason(cfg.stop, st, dt, totals, drying);
    if (!reason.empty() && !(recordDue || everyStep)) {
      pass->syncToHost();
      totals = transportTotals(st);
    }
    if (!reason.empty() || recordDue) record(history, st, totals, core, st.lastLimit);
    if (!reason.empty() || due(out.snapshotEverySteps, out.snapshotEveryTime, st.step, st.time, tPrev)) snapshot();
    const auto now = Clock::now();
    if (reason.empty() &&
        ((out.checkpointEverySteps && st.step % out.checkpointEverySteps == 0) ||
         (out.checkpointEveryWallSeconds > 0 &&
          std::chrono::duration<double>(now - lastCheckpoint).count() >= out.checkpointEveryWallSeconds))) {
      checkpoint();
      lastCheckpoint = Clock::now();
    }
  }
  progress.done();
  sum.wallSeconds = std::chrono::duration<double>(Clock::now() - t0).count();
  checkpoint();
  writer->finish(reason != "interrupted", reason);
  const std::vector<SnapshotInfo> snaps = writer->snapshots();
  writer.reset();
  commitResults(h5, outPath, snaps, st.size(), st.bonds(), history);

  sum.steps = st.step - step0;
  sum.totalSteps = st.step;
  sum.simulatedTime = st.time;
  sum.particles = st.size();
  sum.bonds = st.bonds();
  sum.massRatio = totals.mass0 > 0 ? totals.mass / totals.mass0 : 1.0;
  sum.heatIn = st.heatIn;
  sum.energyResidual = st.heatIn != 0 ? (st.heatIn - st.sensible - st.latent - st.reaction) / st.heatIn : 0.0;
  sum.stopReason = reason;
  sum.backend = pass->name();
  sum.precision = "double";
  return sum;
}

}  // namespace pbpm
