// The coupled hand-over on the device (solver/io/coupled.cpp, Backend::deviceGeometry,
// TransportStepper::pullGeometry/pushGeometry) against the host hand-over it replaces, both with
// the CUDA mechanics and the CUDA transport: a bonded block converting in a 1173 K bed (drying,
// pyrolysis, shrinkage of radii, bond radii and rest lengths) while two platens crush it (bonds
// break, so the transport's bondIntact changes), in double, mixed and float. The host path rounds
// positions to double, radii to the mechanics' particle type and then to its bond type; the device
// kernels do the same conversions, so both runs must be the same bit for bit: every state array of
// the final checkpoint, every transport field (char onset included), the balances and every
// history column. A counting wrapper proves that the device path was taken at every transport step.
// Label gpu; skips itself without a CUDA device.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "crushed_block.h"
#include "same_bytes.h"
#include "scratch_dir.h"
#include "solver/cuda/cuda_backend.h"
#include "solver/cuda/transport.h"
#include "solver/io/results_h5.h"
#include "solver/io/run.h"

namespace pbpm {
namespace {

namespace fs = std::filesystem;
using test::sameBytes;


// The CUDA transport, forwarding everything; `device` false hides pullGeometry (the coupled driver
// then takes the host path), true counts the device hand-overs.
struct Counts {
  int pulls = 0, pushes = 0;
};
Counts counts;
bool devicePath = true;

class Forwarding final : public TransportStepper {
public:
  explicit Forwarding(std::unique_ptr<TransportStepper> t) : t_(std::move(t)) {}
  const char* name() const override { return t_->name(); }
  double step(double dt) override { return t_->step(dt); }
  void syncToHost() override { t_->syncToHost(); }
  void stateChanged() override { t_->stateChanged(); }
  void inputsChanged() override { t_->inputsChanged(); }
  void markCharOnset() override { t_->markCharOnset(); }
  void syncParticlesToHost() override { t_->syncParticlesToHost(); }
  bool pullGeometry(const DeviceGeometry& g) override {
    if (!devicePath) return false;
    const bool ok = t_->pullGeometry(g);
    counts.pulls += ok;
    return ok;
  }
  void pushGeometry(const DeviceGeometry& g, const std::vector<double>& restLength0) override {
    ++counts.pushes;
    t_->pushGeometry(g, restLength0);
  }

private:
  std::unique_ptr<TransportStepper> t_;
};

std::unique_ptr<TransportStepper> transportFactory(TransportState& s, const Scene& scene) {
  return std::make_unique<Forwarding>(makeCudaTransport(s, scene));
}

template <class T>
std::unique_ptr<Backend<T>> backendFactory(State<T>& s, const ModelTables<T>&, const Scene& scene) {
  return makeCudaBackend<T>(s, scene);
}

fs::path dir() {
  static const fs::path d = test::scratchDir("pbpm_cuda_coupled_");
  return d;
}

RunSummary run(const std::string& name, const std::string& precision, bool device) {
  const fs::path scene = dir() / "scene.toml";
  std::ofstream(scene) << test::kCrushedBlock;
  RunOptions o;
  o.scene = scene.string();
  o.out = (dir() / (name + ".h5")).string();
  o.precision = precision;
  o.backend = &backendFactory<double>;
  o.backendFloat = &backendFactory<float>;
  o.transport = &transportFactory;
  o.backendName = "cuda";
  o.quiet = true;
  devicePath = device;
  counts = {};
  return runScene(o);
}

void expectSameRuns(const std::string& a, const std::string& b) {
  const Checkpoint x = readCheckpoint((dir() / (a + ".h5")).string()), y = readCheckpoint((dir() / (b + ".h5")).string());
  const ParticleArrays<double>&p = x.state.particles, &q = y.state.particles;
  EXPECT_TRUE(sameBytes(p.position, q.position));
  EXPECT_TRUE(sameBytes(p.velocity, q.velocity));
  EXPECT_TRUE(sameBytes(p.angularVelocity, q.angularVelocity));
  EXPECT_TRUE(sameBytes(p.force, q.force));
  EXPECT_TRUE(sameBytes(p.radius, q.radius));
  const BondArrays<double>&c = x.state.bonds, &d = y.state.bonds;
  EXPECT_TRUE(sameBytes(c.radius, d.radius));
  EXPECT_TRUE(sameBytes(c.restLength, d.restLength));
  EXPECT_TRUE(sameBytes(c.status, d.status));
  EXPECT_TRUE(sameBytes(c.shearForce, d.shearForce));
  EXPECT_TRUE(sameBytes(c.bendingMoment, d.bendingMoment));
  EXPECT_TRUE(sameBytes(c.torsionMoment, d.torsionMoment));
  ASSERT_TRUE(x.transport && y.transport);
  const TransportState &s = *x.transport, &t = *y.transport;
  EXPECT_EQ(s.step, t.step);
  for (const auto field : {&TransportState::temperature, &TransportState::moisture, &TransportState::biomass,
                           &TransportState::charMass, &TransportState::porosity, &TransportState::radius,
                           &TransportState::externalArea, &TransportState::bondRadius, &TransportState::bondLength,
                           &TransportState::charOnset})
    EXPECT_TRUE(sameBytes(s.*field, t.*field));
  EXPECT_TRUE(sameBytes(s.bondIntact, t.bondIntact));
  EXPECT_EQ(s.heatIn, t.heatIn);
  EXPECT_EQ(s.sensible, t.sensible);
  EXPECT_EQ(s.reaction, t.reaction);
  EXPECT_EQ(s.volatiles, t.volatiles);
  ASSERT_EQ(x.history.names, y.history.names);
  ASSERT_EQ(x.history.rows(), y.history.rows());
  for (std::size_t k = 0; k < x.history.columns.size(); ++k)
    EXPECT_TRUE(sameBytes(x.history.columns[k], y.history.columns[k])) << x.history.names[k];
}

class CudaCoupled : public ::testing::TestWithParam<const char*> {};

TEST_P(CudaCoupled, DeviceHandOverIsTheHostHandOverBitForBit) {
  if (!cudaAvailable()) GTEST_SKIP() << "no CUDA device";
  const std::string precision = GetParam();
  const RunSummary h = run("host-" + precision, precision, false);
  EXPECT_EQ(counts.pulls, 0);
  EXPECT_EQ(counts.pushes, 0);
  const RunSummary g = run("device-" + precision, precision, true);
  const double transportSteps = double(g.totalSteps) * g.dt / g.transportDt;
  std::printf("cuda coupled %s: %llu steps, %d device hand-overs (%.0f transport steps), mass ratio %.4f, "
              "%llu of %llu bonds broken; wall %.2f s host path, %.2f s device path\n",
              precision.c_str(), static_cast<unsigned long long>(g.totalSteps), counts.pulls, transportSteps,
              g.massRatio, static_cast<unsigned long long>(g.brokenBonds), static_cast<unsigned long long>(g.bonds),
              h.wallSeconds, g.wallSeconds);
  // The scene exercises what the hand-over moves: conversion and shrinkage, and broken bonds.
  EXPECT_EQ(g.stopReason, "end_time");
  EXPECT_LT(g.massRatio, 0.5);
  EXPECT_GT(g.brokenBonds, 0u);
  EXPECT_LT(g.brokenBonds, g.bonds);
  EXPECT_NEAR(counts.pulls, transportSteps, 1.0);
  EXPECT_EQ(counts.pushes, counts.pulls);
  EXPECT_EQ(g.totalSteps, h.totalSteps);
  EXPECT_EQ(g.brokenBonds, h.brokenBonds);
  expectSameRuns("host-" + precision, "device-" + precision);
}

INSTANTIATE_TEST_SUITE_P(Precisions, CudaCoupled, ::testing::Values("double", "mixed", "float"));

}  // namespace
}  // namespace pbpm
