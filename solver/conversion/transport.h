#pragma once
// The transport state and pass of a conversion run (Sect. 2.3-2.6): per-particle temperature and
// species masses, the reference values shrinkage needs, and one explicit transport step
//   bond pass:     G_b = k_mean A_b / L_b (Eq. 18) of every intact bond,
//   particle pass: Q_int = sum_b G_b (T_other - T), then conversionStep() (Eqs. 17, 19-23, 30),
//                  then shrinkage (Eqs. 33-35) and the bond factors of Eqs. 36-37,
// in the same order on every backend (the particle -> bond incidence of backend_setup.h), with
// deterministic sums (results do not depend on the number of threads). All fields are double
// whatever the mechanics' real type: a transport step is cheap next to a mechanical one, and the
// energy balance is checked to 1e-3.
//
//   TransportState st = makeTransportState(scene);   // from the scene's particles and bonds
//   TransportPass pass(st, scene);                    // CPU (TBB)
//   pass.step(dt);                                    // one transport step
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "solver/backend.h"
#include "solver/backend_setup.h"
#include "solver/hd.h"
#include "solver/scene.h"

namespace pbpm {

struct TransportState {
  // particles
  std::vector<double> temperature;                  // K
  std::vector<double> moisture, biomass, charMass;  // kg
  std::vector<double> porosity;                     // phi of Eq. 33
  std::vector<double> radius;                       // m, current (Eq. 35)
  std::vector<double> externalArea;                 // m^2, current (A_ext of Eq. 17)
  std::vector<double> mass0, moisture0, biomass0;   // kg at t = 0 (Eq. 33's basis)
  std::vector<double> radius0, area0;               // m, m^2 at t = 0 (or at the last area update)
  double areaScale = 1;                             // thermal.external_area_total / the given areas' sum (1 without it)
  std::vector<Vec3d> position;                      // m: centres (updated by the mechanics when it runs)
  // Coupled runs: the time each particle's char fraction X_C (Eq. 13) first reached kCharOnset, s
  // (-1 before), kept on the host after every transport step (markCharOnset): the paper's
  // "breakages within 0.5 s after a significant change in their char content (dX_C > 0.1)".
  std::vector<double> charOnset;
  // bonds
  std::vector<ParticlePair> pair;
  std::vector<double> bondRadius0, bondLength0;     // m at t = 0
  std::vector<double> bondRadius, bondLength;       // m, current: Eqs. 36-37 (= the mechanics' R_b, l_b)
  std::vector<std::uint8_t> bondIntact;             // 1: conducts (broken bonds carry no heat)
  // balances since t = 0, J (sensible + latent + reaction = heat in, to rounding)
  double heatIn = 0, sensible = 0, latent = 0, reaction = 0;
  double evaporated = 0, volatiles = 0;             // kg released since t = 0
  double time = 0;                                  // s
  std::uint64_t step = 0;
  double lastLimit = 0;                             // s: the local stability limit of the last step
  // Coupled runs: the broken-bond count and the time of the last surface update (their triggers).
  std::uint64_t surfaceBroken = 0;
  double surfaceTime = 0;
  // A lagged surface update (thermal.surface_update_lag > 0) detected at surfaceTime but not yet
  // applied: the area0 it sets (the detected areas re-based by (r0 / r at detection)^2); empty
  // when none is pending. Host only; travels in the checkpoint.
  std::vector<double> pendingArea0;
  // Coupled runs: > 1 while each transport step runs as this many sub-steps (the local limit fell
  // below the step, e.g. after a surface update; solver/io/coupled.cpp); 0 = not split.
  std::uint64_t subSteps = 0;
  std::size_t size() const { return temperature.size(); }
  std::size_t bonds() const { return pair.size(); }
};

// The state at t = 0: T0, wet masses from the material density (moisture fraction of the wet mass),
// areas from the scene (ThermalSettings::areaSource), bond lengths = centre distances.
TransportState makeTransportState(const Scene& scene);

// X_C of a "significant change in the char content" (Sect. 3.3: dX_C > 0.1; X_C starts at 0).
constexpr double kCharOnset = 0.1;
// Whether a particle with these masses (kg) has reached the char onset (X_C >= kCharOnset): the one
// test of markCharOnset and of the CUDA transport's kernel.
PBPM_HD bool charOnsetReached(double moisture, double biomass, double charMass) {
  const double m = moisture + biomass + charMass;
  return m > 0 && charMass >= kCharOnset * m;
}

// Sets charOnset[k] = time for the particles whose X_C reached kCharOnset since the last call.
void markCharOnset(TransportState& st);

// Breakages against the char onset of their bond (the earlier of its two particles'): of `breaks`
// breakages at times t_b of bonds b, how many came within `window` s after the onset
// (0 <= t_b - onset <= window), how many before any onset.
struct OnsetStatistic {
  std::size_t breakages = 0, withinWindow = 0, beforeOnset = 0;
};
OnsetStatistic breakagesAfterCharOnset(const TransportState& st, const std::vector<std::uint32_t>& bond,
                                       const std::vector<double>& time, double window);

// Totals over the pellet (deterministic order).
struct TransportTotals {
  double mass = 0, mass0 = 0, moisture = 0, biomass = 0, charMass = 0, biomass0 = 0;  // kg
  double externalArea = 0;       // m^2
  double meanTemperature = 0;    // K, mass-weighted... plain mean over particles
  double minTemperature = 0, maxTemperature = 0;
  double surfaceTemperature = 0; // K, mean over particles with external area (DESIGN.md contract)
  double volume = 0;             // m^3, sum of the particles' volumes 4/3 pi r^3
};
TransportTotals transportTotals(const TransportState& s);

// The particle nearest the centroid of the initial centres (core temperature of the contract).
std::size_t coreParticle(const TransportState& s);

struct TransportLimit {
  double dt = 1e300;           // s: the largest stable, monotone step (smallest over particles)
  std::int64_t particle = -1;  // the particle that sets it
  std::string describe() const;
};
// The limit now, and for chemistry scenes also at full conversion (every particle at the char
// yield of the bed temperature, shrunk by Eqs. 33-37, char conductivity): the smaller one.
TransportLimit transportLimit(const TransportState& s, const Scene& scene);

// A transport backend: owns its working arrays (and device mirrors), advances a TransportState.
// The CPU one (below) works on the host state directly; the CUDA one (solver/cuda/transport.h)
// keeps the fields on the device and gives the CPU's per-particle results bit for bit.
class TransportStepper {
public:
  virtual ~TransportStepper() = default;
  virtual const char* name() const = 0;
  // One step of length dt (bond pass, particle pass, shrinkage when on). Returns the smallest
  // local stability limit C / (sum G + A h) seen in the step (s), so that a driver can stop a run
  // whose areas or masses moved the limit below dt.
  virtual double step(double dt) = 0;
  // Make the host TransportState current (a no-op on the CPU).
  virtual void syncToHost() = 0;
  // The host changed the state (areas after a surface update, masses on restart): upload what
  // changed before the next step (a no-op on the CPU). Positions and bondIntact alone: inputsChanged().
  virtual void stateChanged() = 0;
  // The lean hand-over of a coupled run, each transport step: the host changed only the positions
  // and bondIntact (the mechanics moved and broke): upload those two (CUDA: 4.3 MB instead of ~65 MB
  // for 0.13 M particles / 1.3 M bonds). Whatever else the host edits goes through stateChanged().
  virtual void inputsChanged() { stateChanged(); }
  // The hand-over on the device instead (a CUDA transport beside the CUDA mechanics,
  // Backend::deviceGeometry): pullGeometry takes the positions and bondIntact from g in place of
  // inputsChanged() (false: not possible here; use the host path); after the step, pushGeometry
  // writes the radii, the bond radii and the rest lengths restLength0 x bondLength / bondLength0
  // (Eq. 36) into g, rounded as the host path rounds them (to g's particle type, then its bond type).
  // The host's positions and bondIntact are then stale until syncToHost().
  virtual bool pullGeometry(const DeviceGeometry& g) {
    (void)g;
    return false;
  }
  virtual void pushGeometry(const DeviceGeometry& g, const std::vector<double>& restLength0) {
    (void)g, (void)restLength0;
  }
  // markCharOnset() of the current state (CUDA: on the device; the host's charOnset with the
  // particle fields).
  virtual void markCharOnset() = 0;
  // Make the host's particle fields current (temperature, species masses, porosity, radius,
  // external area, char onset, the balances): what a history row, the fragments and the stop test
  // read. The bond fields and, after pullGeometry, the positions and bondIntact need syncToHost().
  virtual void syncParticlesToHost() { syncToHost(); }
};

class TransportPass final : public TransportStepper {
public:
  TransportPass(TransportState& state, const Scene& scene);
  const char* name() const override { return "cpu"; }
  double step(double dt) override;
  void syncToHost() override {}
  void stateChanged() override {}
  void markCharOnset() override { pbpm::markCharOnset(s_); }
  // Shrinkage: radii (Eqs. 33-35) and bond factors (Eqs. 36-37) from the current masses; external
  // areas scale with (r/r0)^2 until the next surface update. Called by step() when shrinkage is on.
  void shrink();

private:
  TransportState& s_;
  ConversionLaws laws_;
  ShrinkageParams shrink_;
  bool chemistry_, shrinkage_, mechanics_;
  BondIncidence inc_;
  std::vector<double> conductance_, conductivity_, nextT_;
};

// Makes a transport backend; the CUDA build passes a factory that calls makeCudaTransport, so the
// solver core never links CUDA.
using TransportFactory = std::unique_ptr<TransportStepper> (*)(TransportState& state, const Scene& scene);
std::unique_ptr<TransportStepper> makeCpuTransport(TransportState& state, const Scene& scene);

// The laws a transport pass uses, resolved from the scene (chemistry/drying switches applied).
ConversionLaws transportLaws(const Scene& scene);

}  // namespace pbpm
