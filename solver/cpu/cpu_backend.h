#pragma once
// The CPU backend (TBB). Each step:
//   1. first half kick + drift of all particles (one parallel pass; also the domain check and the
//      largest displacement since the neighbour build);
//   2. particles that left the domain are removed, walls move, the neighbour list is rebuilt when
//      stale;
//   3. bond loads: one pass over bonds, each writing its own slot of per-bond load arrays
//      (models/bond.h, models/breakage.h); bonds that break stop acting in this step;
//   4. contact loads: one pass over the pairs of the neighbour list (models/hertz_mindlin.h);
//   5. gather + walls + second half kick: one pass over particles, summing the loads of their bonds
//      (CSR particle -> bond list) and pairs (CSR of the neighbour list) in a fixed order.
// No atomics and only deterministic reductions (fixed-grain tbb::parallel_deterministic_reduce),
// so the results are bitwise the same for any number of threads. Nothing is allocated per step
// once the arrays have their size (a neighbour rebuild may grow the pair arrays).
#include <cstdint>
#include <vector>

#include "solver/backend.h"
#include "solver/backend_setup.h"
#include "solver/neighbor.h"
#include "solver/params.h"
#include "solver/state.h"

namespace pbpm {

template <class T>
class CpuBackend final : public Backend<T> {
public:
  // state must outlive the backend; scene supplies dt, gravity, domain, contacts and walls.
  CpuBackend(State<T>& state, const ModelTables<T>& tables, const Scene& scene);

  const char* name() const override { return "cpu"; }
  void prime(StepStats& out) override;
  void step(StepStats& out) override;
  Energies energies() override;
  void stateChanged() override;
  void syncToHost() override {}
  void geometryChanged() override {}  // the state is the host's; shrinking radii keep the list valid

  const NeighbourList<T>& neighbours() const { return nl_; }

private:
  void rebuildNeighbours();
  void removeLeaving(StepStats& out);
  void bondLoads(T dt, StepStats& out);
  void pairLoads(T dt);
  void gather(T dt, bool kick, StepStats& out);

  State<T>& s_;
  ModelTables<T> tables_;
  HostSetup<T> setup_;  // dt, gravity, domain, skin, walls, particle -> bond CSR (backend_setup.h)
  std::vector<Vec3<T>> bondForce_, bondTorqueI_, bondTorqueJ_;
  // Mixed precision (Scene::mixedPrecision, T = double): the bond law in float on the ends' double
  // difference (mixedBond), with these parameters; the springs stay in State's double arrays,
  // holding float values (exact), so checkpoints and the CUDA backend's float copies agree.
  bool mixed_ = false;
  std::vector<BondParams<float>> bondFloat_;
  std::vector<Vec3<float>> bondForceF_, bondTorqueIF_, bondTorqueJF_;  // mixed: the loads as the law gave them

  NeighbourList<T> nl_;
  ContactHistory<T> previous_;
  std::vector<std::uint32_t> previousStart_;  // previous_'s pairs of particle i: [start[i], start[i+1])
  std::vector<Vec3<T>> pairForce_, pairTorqueI_, pairTorqueJ_;

  std::vector<std::uint8_t> leaving_;
  bool rebuildRequested_ = true;
};

}  // namespace pbpm
