// Analytic reference: transient conduction in a finite solid cylinder with convection on the whole
// outer surface (mantle and both end faces).
//
// Independent of the solver: only the standard library (<cmath>'s std::cyl_bessel_j) is used.
//
// Cylinder 0 <= r <= R, -L/2 <= z <= L/2, conductivity k, volumetric heat capacity rhoC
// (alpha = k / rhoC), uniform initial temperature T0, heat transfer coefficient h to the ambient
// T_inf on all surfaces. With theta = T - T_inf the solution is the product (separation of
// variables; Carslaw & Jaeger; Incropera Sect. 5.8)
//     theta(r, z, t) / theta_i = C(r, t) * P(z, t),   theta_i = T0 - T_inf,
//   infinite cylinder  C = sum_n C_n exp(-zeta_n^2 Fo_r) J0(zeta_n r / R),  Fo_r = alpha t / R^2,
//     zeta_n J1(zeta_n) / J0(zeta_n) = Bi_r = h R / k,
//     C_n = 2 J1(zeta_n) / (zeta_n (J0(zeta_n)^2 + J1(zeta_n)^2)),
//   plane wall (half-thickness H = L/2)  P = sum_m D_m exp(-lambda_m^2 Fo_z) cos(lambda_m z / H),
//     Fo_z = alpha t / H^2,  lambda_m tan(lambda_m) = Bi_z = h H / k,
//     D_m = 4 sin(lambda_m) / (2 lambda_m + sin(2 lambda_m)).
//
// Roots: lambda_m is the single root of lambda sin(lambda) - Bi cos(lambda) in
// [(m-1) pi, (m-1) pi + pi/2]; zeta_n the single root of zeta J1(zeta) - Bi J0(zeta) between
// consecutive zeros of J0 (j_{0,0} := 0), where zeta J1 / J0 runs monotonically through all
// values. The J0 zeros are themselves found numerically (bracket around McMahon's
// (n - 1/4) pi). Every root is solved to full double precision by Newton's method safeguarded
// by its bracket (bisection whenever a Newton step would leave it).
//
// Truncation: nTerms terms of each series (default 200). temperature() throws std::domain_error
// when the first neglected term would not be negligible (exp(-root_N^2 Fo) > 1e-15), i.e. for
// Fo below ~1e-4 with 200 terms; pass a larger nTerms for earlier times. t = 0 returns T0.
// Terms whose factor exp(-root^2 Fo) is below 1e-18 are skipped (the sums stop there: the roots
// increase and the coefficients are bounded by ~1.6), which makes late times cheap.
// Accuracy: ~1e-13 of theta_i, limited by round-off and by libstdc++'s J0, whose absolute error
// grows to ~1e-13 near x ~ 600 (checked against mpmath; it moves the 200th J0 zero by 5e-12).
#pragma once

#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace pbpm::reference {

namespace cylinder_detail {
inline constexpr double kPi = 3.14159265358979323846;

// Root of f in [a, b] (f(a), f(b) of opposite sign). fd(x) returns {f(x), f'(x)}. Newton steps
// safeguarded by the bracket (a bisection step whenever Newton would leave it), run until the
// step is at round-off level; the bracket always contains the root.
template <class FD>
double bracketedNewton(FD fd, double a, double b) {
  const double fa = fd(a)[0], fb = fd(b)[0];
  if (fa == 0) return a;
  if (fb == 0) return b;
  if ((fa > 0) == (fb > 0)) throw std::runtime_error("bracketedNewton: no sign change in bracket");
  const bool riseFromA = fa < 0;
  double x = 0.5 * (a + b);
  for (int i = 0; i < 200; ++i) {
    const auto v = fd(x);
    if (v[0] == 0) return x;
    if ((v[0] < 0) == riseFromA)
      a = x;
    else
      b = x;
    double xn = v[1] != 0 ? x - v[0] / v[1] : 0.5 * (a + b);
    if (!(xn > a && xn < b)) xn = 0.5 * (a + b);
    if (std::abs(xn - x) <= 4e-16 * std::abs(x) || b - a <= 4e-16 * std::abs(x)) return xn;
    x = xn;
  }
  return x;
}
}  // namespace cylinder_detail

inline double besselJ0(double x) { return std::cyl_bessel_j(0.0, x); }
inline double besselJ1(double x) { return std::cyl_bessel_j(1.0, x); }

// The first n positive zeros of J0.
inline std::vector<double> besselJ0Zeros(int n) {
  using cylinder_detail::kPi;
  std::vector<double> z;
  z.reserve(n > 0 ? n : 0);
  for (int k = 1; k <= n; ++k) {
    const double beta = (k - 0.25) * kPi;  // McMahon: j_{0,k} = beta + 1/(8 beta) - ...
    double a = beta - 0.2, b = beta + 0.3;  // one zero only: zeros are ~pi apart
    if ((besselJ0(a) > 0) == (besselJ0(b) > 0)) throw std::runtime_error("besselJ0Zeros: bracket");
    z.push_back(cylinder_detail::bracketedNewton(
        [](double x) { return std::array<double, 2>{besselJ0(x), -besselJ1(x)}; }, a, b));
  }
  return z;
}

// First n roots of lambda tan(lambda) = Bi (Bi > 0).
inline std::vector<double> planeWallEigenvalues(double Bi, int n) {
  using cylinder_detail::kPi;
  if (!(Bi > 0)) throw std::invalid_argument("planeWallEigenvalues: Bi must be > 0");
  std::vector<double> r;
  for (int m = 1; m <= n; ++m) {
    const double a = (m - 1) * kPi, b = a + 0.5 * kPi;
    r.push_back(cylinder_detail::bracketedNewton(
        [Bi](double x) {
          const double s = std::sin(x), c = std::cos(x);
          return std::array<double, 2>{x * s - Bi * c, s + x * c + Bi * s};
        },
        a, b));
  }
  return r;
}
inline double planeWallCoefficient(double lambda) {
  return 4.0 * std::sin(lambda) / (2.0 * lambda + std::sin(2.0 * lambda));
}

// First n roots of zeta J1(zeta) / J0(zeta) = Bi (Bi > 0).
inline std::vector<double> cylinderEigenvalues(double Bi, int n) {
  if (!(Bi > 0)) throw std::invalid_argument("cylinderEigenvalues: Bi must be > 0");
  const std::vector<double> zeros = besselJ0Zeros(n);
  std::vector<double> r;
  for (int i = 0; i < n; ++i) {
    const double a = i == 0 ? 0.0 : zeros[i - 1], b = zeros[i];
    r.push_back(cylinder_detail::bracketedNewton(
        [Bi](double x) {
          const double j0 = besselJ0(x), j1 = besselJ1(x);
          return std::array<double, 2>{x * j1 - Bi * j0, x * j0 + Bi * j1};  // (x J1)' = x J0
        },
        a, b));
  }
  return r;
}
inline double cylinderCoefficient(double zeta) {
  const double j0 = besselJ0(zeta), j1 = besselJ1(zeta);
  return 2.0 * j1 / (zeta * (j0 * j0 + j1 * j1));
}

class CylinderConduction {
 public:
  CylinderConduction(double R, double L, double k, double rhoC, double h, double T0, double Tinf,
                     int nTerms = 200)
      : R_(R), H_(0.5 * L), k_(k), rhoC_(rhoC), h_(h), T0_(T0), Tinf_(Tinf) {
    if (!(R > 0) || !(L > 0) || !(k > 0) || !(rhoC > 0) || h < 0 || nTerms < 1)
      throw std::invalid_argument("CylinderConduction: bad parameters");
    if (h > 0) {
      zeta_ = cylinderEigenvalues(biotRadial(), nTerms);
      lambda_ = planeWallEigenvalues(biotAxial(), nTerms);
      for (double z : zeta_) Cn_.push_back(cylinderCoefficient(z));
      for (double l : lambda_) Dm_.push_back(planeWallCoefficient(l));
    }
  }

  double alpha() const { return k_ / rhoC_; }
  double biotRadial() const { return h_ * R_ / k_; }
  double biotAxial() const { return h_ * H_ / k_; }
  double fourierRadial(double t) const { return alpha() * t / (R_ * R_); }
  double fourierAxial(double t) const { return alpha() * t / (H_ * H_); }
  const std::vector<double>& radialEigenvalues() const { return zeta_; }
  const std::vector<double>& axialEigenvalues() const { return lambda_; }
  const std::vector<double>& radialCoefficients() const { return Cn_; }
  const std::vector<double>& axialCoefficients() const { return Dm_; }

  // Infinite-cylinder factor C(r, t) = theta / theta_i.
  double radialFactor(double r, double t) const {
    check(t);
    if (r < 0 || r > R_ * (1 + 1e-12)) throw std::out_of_range("CylinderConduction: r outside [0, R]");
    if (t == 0 || h_ == 0) return 1.0;
    const double Fo = fourierRadial(t);
    truncationCheck(zeta_.back(), Fo);
    double s = 0.0;
    for (std::size_t n = 0; n < zeta_.size(); ++n) {
      const double e = std::exp(-zeta_[n] * zeta_[n] * Fo);
      if (e < kNegligible) break;  // |C_n J0| <= ~1 and e falls faster than geometrically
      s += Cn_[n] * e * besselJ0(zeta_[n] * r / R_);
    }
    return s;
  }

  // Plane-wall factor P(z, t) = theta / theta_i, z in [-L/2, L/2].
  double axialFactor(double z, double t) const {
    check(t);
    if (std::abs(z) > H_ * (1 + 1e-12)) throw std::out_of_range("CylinderConduction: |z| > L/2");
    if (t == 0 || h_ == 0) return 1.0;
    const double Fo = fourierAxial(t);
    truncationCheck(lambda_.back(), Fo);
    double s = 0.0;
    for (std::size_t m = 0; m < lambda_.size(); ++m) {
      const double e = std::exp(-lambda_[m] * lambda_[m] * Fo);
      if (e < kNegligible) break;
      s += Dm_[m] * e * std::cos(lambda_[m] * z / H_);
    }
    return s;
  }

  double temperature(double r, double z, double t) const {
    return Tinf_ + (T0_ - Tinf_) * radialFactor(r, t) * axialFactor(z, t);
  }

  // Volume-averaged temperature: cross-section mean of J0(zeta r/R) is 2 J1(zeta)/zeta, the
  // mean of cos(lambda z/H) over [-H, H] is sin(lambda)/lambda.
  double meanTemperature(double t) const {
    check(t);
    if (t == 0 || h_ == 0) return T0_;
    const double Fr = fourierRadial(t), Fz = fourierAxial(t);
    truncationCheck(zeta_.back(), Fr);
    truncationCheck(lambda_.back(), Fz);
    double sr = 0.0, sz = 0.0;
    for (std::size_t n = 0; n < zeta_.size(); ++n) {
      const double e = std::exp(-zeta_[n] * zeta_[n] * Fr);
      if (e < kNegligible) break;
      sr += Cn_[n] * e * 2.0 * besselJ1(zeta_[n]) / zeta_[n];
    }
    for (std::size_t m = 0; m < lambda_.size(); ++m) {
      const double e = std::exp(-lambda_[m] * lambda_[m] * Fz);
      if (e < kNegligible) break;
      sz += Dm_[m] * e * std::sin(lambda_[m]) / lambda_[m];
    }
    return Tinf_ + (T0_ - Tinf_) * sr * sz;
  }

 private:
  static constexpr double kNegligible = 1e-18;  // terms with exp(-root^2 Fo) below this are dropped
  static void check(double t) {
    if (!(t >= 0)) throw std::domain_error("CylinderConduction: t < 0");
  }
  static void truncationCheck(double lastRoot, double Fo) {
    if (std::exp(-lastRoot * lastRoot * Fo) > 1e-15)
      throw std::domain_error("CylinderConduction: time too small for nTerms series terms");
  }

  double R_, H_, k_, rhoC_, h_, T0_, Tinf_;
  std::vector<double> zeta_, lambda_, Cn_, Dm_;
};

}  // namespace pbpm::reference
