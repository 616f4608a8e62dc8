#pragma once
// Compulsory DRAM traffic of one step of the CUDA backend (bytes), for bench_gpu_step: every array
// a kernel touches counted once per kernel (particle data reused between bonds is assumed to hit
// L2). The model is in docs/solver-gpu.md ("Performance model"); achieved bandwidth = this / time
// per step. Plain host arithmetic (no CUDA); it follows the kernels of solver/cuda/ and must be
// updated with them.
#include <cstddef>

namespace pbpm::bench {

// r: bytes of the particles' real type; rb: of the bonds' (r, or 4 under mixed precision).
inline double cudaStepBytes(std::size_t n, std::size_t nb, std::size_t entries, std::size_t np, std::size_t walls,
                            std::size_t r, std::size_t rb, bool contacts, bool tracking) {
  const double N = double(n), B = double(nb), E = double(entries), P = contacts ? double(np) : 0.0, R = double(r);
  const double v3 = 3 * R, Rb = double(rb), v3b = 3 * Rb;
  double bytes = 0;
  // (no drift pass: the gather performs the next step's drift, below)
  // bonds: status, pair, material, radius, rest length, history (shear, bending, torsion; read +
  // write), the load record (force on j, torques on i and j); x v w of the particles once.
  bytes += B * (1 + 8 + 2 + 2 * Rb + 2 * (2 * v3b + Rb) + 3 * v3b) + N * 3 * v3;
  // pairs: pair, shear (read + write), three loads; x v w radius mass inertia material once.
  if (contacts) bytes += P * (8 + 2 * v3 + 3 * v3) + N * (3 * v3 + 3 * R + 2);
  // gather: flags, CSR starts and entries, the load records once, pair CSR + loads, particle
  // data, force/torque/velocity writes, the next drift's x v w, wall history (read + write); the
  // block partial sums are negligible.
  bytes += N * (1 + 4) + E * 4 + B * 3 * v3b;
  if (contacts) bytes += N * 8 + P * (4 + 3 * v3);
  bytes += N * (3 * v3 + 3 * R + 2) + N * (4 * v3 + 3 * v3) + N * double(walls) * 2 * v3;
  // the next drift's neighbour-list tracking: xBuild, rBuild
  if (tracking) bytes += N * (v3 + R);
  return bytes;
}

}  // namespace pbpm::bench
