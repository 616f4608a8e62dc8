#pragma once
// The one small vector type of the solver, templated on the real type (double by default; float is
// instantiated so that its accuracy can be measured). Plain aggregate: it can live in device memory,
// be copied with memcpy and be reinterpreted from three contiguous reals.
#include <cmath>

#include "solver/hd.h"

namespace pbpm {

template <class T>
struct Vec3 {
  using value_type = T;
  T x, y, z;

  PBPM_HD Vec3& operator+=(const Vec3& o) {
    x += o.x; y += o.y; z += o.z;
    return *this;
  }
  PBPM_HD Vec3& operator-=(const Vec3& o) {
    x -= o.x; y -= o.y; z -= o.z;
    return *this;
  }
  PBPM_HD Vec3& operator*=(T s) {
    x *= s; y *= s; z *= s;
    return *this;
  }
};

using Vec3d = Vec3<double>;

template <class T> PBPM_HD Vec3<T> operator+(const Vec3<T>& a, const Vec3<T>& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
template <class T> PBPM_HD Vec3<T> operator-(const Vec3<T>& a, const Vec3<T>& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
template <class T> PBPM_HD Vec3<T> operator-(const Vec3<T>& a) { return {-a.x, -a.y, -a.z}; }
template <class T> PBPM_HD Vec3<T> operator*(const Vec3<T>& a, T s) { return {a.x * s, a.y * s, a.z * s}; }
template <class T> PBPM_HD Vec3<T> operator*(T s, const Vec3<T>& a) { return {a.x * s, a.y * s, a.z * s}; }
// One division, three multiplications (divisions dominate the cost of the per-bond law).
template <class T> PBPM_HD Vec3<T> operator/(const Vec3<T>& a, T s) { return a * (T(1) / s); }
template <class T> PBPM_HD bool operator==(const Vec3<T>& a, const Vec3<T>& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }

template <class T> PBPM_HD T dot(const Vec3<T>& a, const Vec3<T>& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T> PBPM_HD Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T> PBPM_HD T norm2(const Vec3<T>& a) { return dot(a, a); }
// Unqualified sqrt / fabs (after using std::...): the CPU's SIMD packs (solver/cpu/simd.h) bring
// their own by argument-dependent lookup, so the laws instantiate on them unchanged.
template <class T> PBPM_HD T norm(const Vec3<T>& a) {
  using std::sqrt;
  return sqrt(dot(a, a));
}

// c ? a : b, written as a call so that the laws also run on SIMD packs (solver/cpu/simd.h), whose
// comparisons give lane masks and whose pick takes both sides; the scalar laws compute both sides
// where they use pick (each is needed in the common case anyway).
template <class T> PBPM_HD T pick(bool c, const T& a, const T& b) { return c ? a : b; }

// The part of v perpendicular to the unit vector n.
template <class T> PBPM_HD Vec3<T> tangential(const Vec3<T>& v, const Vec3<T>& n) { return v - n * dot(v, n); }

template <class U, class T> PBPM_HD Vec3<U> vec3Cast(const Vec3<T>& a) {
  return {static_cast<U>(a.x), static_cast<U>(a.y), static_cast<U>(a.z)};
}

// What a bond's frame does in one step: the smallest rotation taking the unit vector a onto the
// unit vector b (about their common normal), followed by a rotation by phi about b. Both are
// written with Gibbs vectors g = tan(angle/2) axis, for which
//   R v = v + 2/(1+|g|^2) g x (v + g x v)
// is exact and orthogonal, with no trigonometry:
// - a -> b: g1 = (a x b)/(1 + a.b) exactly (|a x b| = sin, 1 + a.b = 1 + cos); ill defined for
//   antiparallel a, b (1 + a.b <= 1e-6), which the solver never meets within one step: that part is
//   then skipped;
// - phi about b: g2 = (phi/2) b, i.e. the angle 2 atan(phi/2), which differs from phi by phi^3/12,
//   below 1e-7 of the increment for the phi = omega dt < 1e-2 rad of a stable step;
// - the composition (first g1, then g2) is the quaternion product (1, g2)(1, g1):
//   g = g1 + g2 + g2 x g1 (g1 . g2 = 0 because g1 is perpendicular to b).
// Computed once, applied to several vectors (~30 flops each).
template <class T>
struct FrameRotation {
  Vec3<T> g;
  T s;

  PBPM_HD FrameRotation(const Vec3<T>& a, const Vec3<T>& b, T phi) {
    const T onePlusC = T(1) + dot(a, b);
    const Vec3<T> g1 = pick(onePlusC > T(1e-6), cross(a, b) * (T(1) / onePlusC), Vec3<T>{T(0), T(0), T(0)});
    const Vec3<T> g2 = b * (T(0.5) * phi);
    g = g1 + g2 + cross(g2, g1);
    s = T(2) / (T(1) + dot(g, g));
  }
  PBPM_HD Vec3<T> operator()(const Vec3<T>& v) const { return v + cross(g, v + cross(g, v)) * s; }
};

template <class T> PBPM_HD Vec3<T> rotateOnto(const Vec3<T>& a, const Vec3<T>& b, const Vec3<T>& v) {
  return FrameRotation<T>(a, b, T(0))(v);
}
template <class T> PBPM_HD Vec3<T> rotateAbout(const Vec3<T>& n, T phi, const Vec3<T>& v) {
  return FrameRotation<T>(n, n, phi)(v);
}

}  // namespace pbpm
