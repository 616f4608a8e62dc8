#include "solver/state_convert.h"

#include <vector>

namespace pbpm {
namespace {

template <class To, class From>
Vec3<To> cast(const Vec3<From>& v) {
  return {static_cast<To>(v.x), static_cast<To>(v.y), static_cast<To>(v.z)};
}

template <class To, class From>
std::vector<To> cast(const std::vector<From>& v) {
  std::vector<To> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) out[k] = static_cast<To>(v[k]);
  return out;
}

// A field added to State must be converted below: these fail when the layout changes.
using Vec = std::vector<double>;
static_assert(sizeof(ParticleArrays<double>) == 10 * sizeof(Vec), "convertState: update for the new particle field");
static_assert(sizeof(BondArrays<double>) == 8 * sizeof(Vec), "convertState: update for the new bond field");
static_assert(sizeof(WallArrays<double>) == 3 * sizeof(Vec), "convertState: update for the new wall field");
static_assert(sizeof(ContactHistory<double>) == 2 * sizeof(Vec), "convertState: update for the new contact field");
static_assert(sizeof(State<double>) == 24 * sizeof(Vec) + sizeof(double) + sizeof(std::uint64_t),
              "convertState: update for the new state field");

template <class To, class From>
std::vector<Vec3<To>> cast(const std::vector<Vec3<From>>& v) {
  std::vector<Vec3<To>> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k) out[k] = cast<To>(v[k]);
  return out;
}

}  // namespace

template <class To, class From>
State<To> convertState(const State<From>& s) {
  State<To> o;
  const ParticleArrays<From>& p = s.particles;
  ParticleArrays<To>& q = o.particles;
  q.position = cast<To>(p.position);
  q.velocity = cast<To>(p.velocity);
  q.angularVelocity = cast<To>(p.angularVelocity);
  q.force = cast<To>(p.force);
  q.torque = cast<To>(p.torque);
  q.radius = cast<To>(p.radius);
  q.mass = cast<To>(p.mass);
  q.inertia = cast<To>(p.inertia);
  q.material = p.material;
  q.flags = p.flags;
  const BondArrays<From>& b = s.bonds;
  BondArrays<To>& c = o.bonds;
  c.pair = b.pair;
  c.radius = cast<To>(b.radius);
  c.restLength = cast<To>(b.restLength);
  c.material = b.material;
  c.shearForce = cast<To>(b.shearForce);
  c.bendingMoment = cast<To>(b.bendingMoment);
  c.torsionMoment = cast<To>(b.torsionMoment);
  c.status = b.status;
  o.walls.plane.reserve(s.walls.plane.size());
  for (const WallPlane<From>& w : s.walls.plane)
    o.walls.plane.push_back({cast<To>(w.point), cast<To>(w.normal), cast<To>(w.velocity)});
  o.walls.material = s.walls.material;
  o.walls.name = s.walls.name;
  o.contacts.pair = s.contacts.pair;
  o.contacts.shear = cast<To>(s.contacts.shear);
  o.wallShear = cast<To>(s.wallShear);
  o.time = s.time;
  o.step = s.step;
  return o;
}

template State<double> convertState<double, float>(const State<float>&);
template State<float> convertState<float, double>(const State<double>&);
template State<double> convertState<double, double>(const State<double>&);
template State<float> convertState<float, float>(const State<float>&);

}  // namespace pbpm
