#pragma once
// N-lane packs of float or double for the CPU backend's bond loop (GCC / Clang vector extensions,
// SSE on the x86-64-v2 baseline). The laws of models/ are templates on their real type; on
// Pack<T, N> they compute N bonds at once with, per lane, exactly the IEEE operations of the scalar
// law in the same order (+ - * / and sqrt are correctly rounded in SSE as in scalar code, there is
// no FMA on x86-64-v2 and no fast-math), so every lane is bit for bit the scalar result — and the
// CUDA kernels', which call the same law. tests/solver/test_simd.cpp checks it lane by lane.
//
// Comparisons give lane masks; pick(mask, a, b) takes both sides (the laws call pick where a
// scalar would branch: solver/vec3.h). sqrt and fabs are found by argument-dependent lookup (the
// laws call them unqualified after `using std::sqrt`).
#include <immintrin.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "solver/vec3.h"

namespace pbpm::cpu {

template <class T, int N>
struct PackMask;

template <class T, int N>
struct Pack {
  typedef T V __attribute__((vector_size(sizeof(T) * N)));
  V v;

  Pack() = default;
  // T(s) in every lane, as the scalar law converts: x - 0 is x for every x, -0 included (x + 0
  // would turn -0 into +0).
  explicit Pack(double s) : v(T(s) - V{}) {}
  static Pack of(V x) {
    Pack p;
    p.v = x;
    return p;
  }
  // N contiguous values (the lanes' staging arrays of the bond loop: one vector load, not N inserts).
  static Pack load(const T* p) {
    Pack r;
    std::memcpy(&r.v, p, sizeof(V));
    return r;
  }
  void store(T* p) const { std::memcpy(p, &v, sizeof(V)); }
  T operator[](int l) const { return v[l]; }
  void set(int l, T x) { v[l] = x; }

  Pack& operator+=(const Pack& o) { v += o.v; return *this; }
  Pack& operator-=(const Pack& o) { v -= o.v; return *this; }
  Pack& operator*=(const Pack& o) { v *= o.v; return *this; }
  friend Pack operator+(const Pack& a, const Pack& b) { return of(a.v + b.v); }
  friend Pack operator-(const Pack& a, const Pack& b) { return of(a.v - b.v); }
  friend Pack operator*(const Pack& a, const Pack& b) { return of(a.v * b.v); }
  friend Pack operator/(const Pack& a, const Pack& b) { return of(a.v / b.v); }
  friend Pack operator-(const Pack& a) { return of(-a.v); }
  friend PackMask<T, N> operator>(const Pack& a, const Pack& b) { return {a.v > b.v}; }
  friend PackMask<T, N> operator<(const Pack& a, const Pack& b) { return {a.v < b.v}; }
};

template <class T, int N>
struct PackMask {
  typedef decltype(typename Pack<T, N>::V{} > typename Pack<T, N>::V{}) M;
  M m;
};

template <class T, int N>
Pack<T, N> pick(const PackMask<T, N>& c, const Pack<T, N>& a, const Pack<T, N>& b) {
  return Pack<T, N>::of(c.m ? a.v : b.v);
}

template <class T, int N>
Vec3<Pack<T, N>> pick(const PackMask<T, N>& c, const Vec3<Pack<T, N>>& a, const Vec3<Pack<T, N>>& b) {
  return {pick(c, a.x, b.x), pick(c, a.y, b.y), pick(c, a.z, b.z)};
}

// Lane-wise sqrt and |x| (correctly rounded / exact, as std::sqrt and std::fabs).
template <class T, int N>
Pack<T, N> sqrt(const Pack<T, N>& a) {
  using V = typename Pack<T, N>::V;
  if constexpr (sizeof(V) == 16 && sizeof(T) == 4) {
    return Pack<T, N>::of((V)_mm_sqrt_ps((__m128)a.v));
  } else if constexpr (sizeof(V) == 16 && sizeof(T) == 8) {
    return Pack<T, N>::of((V)_mm_sqrt_pd((__m128d)a.v));
  } else {
    V r;
    for (int l = 0; l < N; ++l) r[l] = std::sqrt(a.v[l]);
    return Pack<T, N>::of(r);
  }
}

template <class T, int N>
Pack<T, N> fabs(const Pack<T, N>& a) {
  using V = typename Pack<T, N>::V;
  using I = std::conditional_t<sizeof(T) == 4, std::int32_t, std::int64_t>;
  typedef I IV __attribute__((vector_size(sizeof(T) * N)));
  IV bits = (IV)a.v;
  bits &= std::numeric_limits<I>::max();  // clear the sign bit, as fabs
  return Pack<T, N>::of((V)bits);
}

// N vectors staged as three arrays of N lanes, and back.
template <class T, int N>
struct Lanes3 {
  alignas(16) T x[N], y[N], z[N];
  void set(int l, const Vec3<T>& a) { x[l] = a.x, y[l] = a.y, z[l] = a.z; }
  Vec3<T> get(int l) const { return {x[l], y[l], z[l]}; }
  Vec3<Pack<T, N>> pack() const { return {Pack<T, N>::load(x), Pack<T, N>::load(y), Pack<T, N>::load(z)}; }
  void unpack(const Vec3<Pack<T, N>>& a) { a.x.store(x), a.y.store(y), a.z.store(z); }
};

}  // namespace pbpm::cpu
