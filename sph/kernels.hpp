#pragma once
// SPH smoothing kernels W(r, h), normalised so that the integral of W over
// R^D is 1, with compact support `support * h`. Each kernel is a stateless value
// type templated on the dimension D; `dw_dr` is dW/dr (<= 0 on the support).
// The gradient with respect to r_j of W(|r_j - r_k|, h) is
//   grad_j W_jk = (r_j - r_k) / |r_j - r_k| * dw_dr  =  r_jk F_jk,  F_jk <= 0.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace thermosph {

namespace kernel_detail {
constexpr double pi = std::numbers::pi;
template <int D>
constexpr double h_power(double h) {
  if constexpr (D == 1)
    return h;
  else if constexpr (D == 2)
    return h * h;
  else
    return h * h * h;
}
}  // namespace kernel_detail

/// Cubic B-spline (Monaghan & Lattanzio 1985), support 2h.
/// W = sigma_D / h^D * { 1 - 3/2 q^2 + 3/4 q^3 (q < 1); 1/4 (2 - q)^3 (1 <= q < 2) }
/// sigma_1 = 2/3, sigma_2 = 10/(7 pi), sigma_3 = 1/pi.
template <int D>
struct CubicSpline {
  static constexpr double support = 2.0;
  static constexpr const char* name = "cubic_spline";
  static constexpr double sigma = D == 1   ? 2.0 / 3.0
                                  : D == 2 ? 10.0 / (7.0 * kernel_detail::pi)
                                           : 1.0 / kernel_detail::pi;
  static double w(double r, double h) {
    const double q = r / h;
    const double s = sigma / kernel_detail::h_power<D>(h);
    if (q < 1.0) return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return s * 0.25 * t * t * t;
    }
    return 0.0;
  }
  static double dw_dr(double r, double h) {
    const double q = r / h;
    const double s = sigma / (kernel_detail::h_power<D>(h) * h);
    if (q < 1.0) return s * (-3.0 * q + 2.25 * q * q);
    if (q < 2.0) {
      const double t = 2.0 - q;
      return -s * 0.75 * t * t;
    }
    return 0.0;
  }
  /// W and dW/dr together, the hot path: one division and no branch. With
  /// a = max(0, 2 - q), b = max(0, 1 - q):
  ///   W = s (a^3/4 - b^3),  dW/dr = (s/h) (3 b^2 - 3/4 a^2)
  /// (for q < 1 this expands to 1 - 3/2 q^2 + 3/4 q^3 and -3q + 9/4 q^2), so the
  /// branch on q, unpredictable over a neighbour row, compiles to max instructions.
  static void w_and_dw_dr(double r, double h, double& w, double& dw) {
    const double inv_h = 1.0 / h, q = r * inv_h;
    const double s = sigma * kernel_detail::h_power<D>(inv_h);
    const double a = std::max(0.0, 2.0 - q), b = std::max(0.0, 1.0 - q);
    w = s * (0.25 * a * a * a - b * b * b);
    dw = s * inv_h * (3.0 * b * b - 0.75 * a * a);
  }
};

/// Quadratic spline of Johnson & Beissel (1996), support 2h, dW/dr < 0 for all
/// q > 0 (no pairing minimum at the origin). W = sigma_D/h^D (3/16 q^2 - 3/4 q + 3/4),
/// sigma_1 = 1, sigma_2 = 2/pi, sigma_3 = 5/(4 pi).
template <int D>
struct QuadraticSpline {
  static constexpr double support = 2.0;
  static constexpr const char* name = "quadratic_spline";
  static constexpr double sigma = D == 1 ? 1.0 : D == 2 ? 2.0 / kernel_detail::pi : 5.0 / (4.0 * kernel_detail::pi);
  static double w(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    return sigma / kernel_detail::h_power<D>(h) * (0.1875 * q * q - 0.75 * q + 0.75);
  }
  static double dw_dr(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    return sigma / (kernel_detail::h_power<D>(h) * h) * (0.375 * q - 0.75);
  }
};

namespace kernel_detail {
// Integrals of exp(-q^2) and exp(-q^2)(D/2 + 1 - q^2) over the D-ball of radius 3,
// in closed form (erf), so the truncated kernels below integrate to exactly 1.
template <int D>
inline double gaussian_mass() {
  const double e9 = std::exp(-9.0), erf3 = std::erf(3.0);
  if constexpr (D == 1)
    return std::sqrt(pi) * erf3;
  else if constexpr (D == 2)
    return pi * (1.0 - e9);
  else
    return std::pow(pi, 1.5) * erf3 - 6.0 * pi * e9;
}
template <int D>
inline double super_gaussian_mass() {
  const double e9 = std::exp(-9.0), erf3 = std::erf(3.0);
  if constexpr (D == 1)
    return std::sqrt(pi) * erf3 + 3.0 * e9;
  else if constexpr (D == 2)
    return pi * (1.0 + 8.0 * e9);
  else
    return std::pow(pi, 1.5) * erf3 + 48.0 * pi * e9;
}
}  // namespace kernel_detail

/// Gaussian W = C_D/h^D exp(-q^2), truncated at q = 3 and renormalised (C_D is the
/// inverse of the truncated integral, not pi^(-D/2)).
template <int D>
struct Gaussian {
  static constexpr double support = 3.0;
  static constexpr const char* name = "gaussian";
  static double norm() {
    static const double c = 1.0 / kernel_detail::gaussian_mass<D>();
    return c;
  }
  static double w(double r, double h) {
    const double q = r / h;
    if (q >= 3.0) return 0.0;
    return norm() / kernel_detail::h_power<D>(h) * std::exp(-q * q);
  }
  static double dw_dr(double r, double h) {
    const double q = r / h;
    if (q >= 3.0) return 0.0;
    return norm() / (kernel_detail::h_power<D>(h) * h) * (-2.0 * q) * std::exp(-q * q);
  }
};

/// Super-Gaussian (Monaghan 1992, fourth order): W = C_D/h^D exp(-q^2)(D/2 + 1 - q^2),
/// truncated at q = 3 and renormalised. Negative for q^2 > D/2 + 1.
template <int D>
struct SuperGaussian {
  static constexpr double support = 3.0;
  static constexpr const char* name = "super_gaussian";
  static constexpr double a = D / 2.0 + 1.0;
  static double norm() {
    static const double c = 1.0 / kernel_detail::super_gaussian_mass<D>();
    return c;
  }
  static double w(double r, double h) {
    const double q = r / h;
    if (q >= 3.0) return 0.0;
    return norm() / kernel_detail::h_power<D>(h) * std::exp(-q * q) * (a - q * q);
  }
  static double dw_dr(double r, double h) {
    const double q = r / h;
    if (q >= 3.0) return 0.0;
    return norm() / (kernel_detail::h_power<D>(h) * h) * (-2.0 * q) * std::exp(-q * q) * (a + 1.0 - q * q);
  }
};

/// Wendland C2 (Wendland 1995; Dehnen & Aly 2012 normalisation), support 2h.
/// 1D: 5/8 (1 - q/2)^3 (1 + 3q/2);  2D/3D: sigma (1 - q/2)^4 (1 + 2q),
/// sigma_2 = 7/(4 pi), sigma_3 = 21/(16 pi).
template <int D>
struct WendlandC2 {
  static constexpr double support = 2.0;
  static constexpr const char* name = "wendland_c2";
  static constexpr double sigma = D == 1   ? 5.0 / 8.0
                                  : D == 2 ? 7.0 / (4.0 * kernel_detail::pi)
                                           : 21.0 / (16.0 * kernel_detail::pi);
  static double w(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double s = sigma / kernel_detail::h_power<D>(h);
    if constexpr (D == 1)
      return s * t * t * t * (1.0 + 1.5 * q);
    else
      return s * t * t * t * t * (1.0 + 2.0 * q);
  }
  static double dw_dr(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double s = sigma / (kernel_detail::h_power<D>(h) * h);
    if constexpr (D == 1)
      return s * (-3.0 * q) * t * t;
    else
      return s * (-5.0 * q) * t * t * t;
  }
  /// W and dW/dr together without a branch: t = max(0, 1 - q/2) is 0 outside the support.
  static void w_and_dw_dr(double r, double h, double& w, double& dw) {
    const double inv_h = 1.0 / h, q = r * inv_h;
    const double s = sigma * kernel_detail::h_power<D>(inv_h);
    const double t = std::max(0.0, 1.0 - 0.5 * q), t3 = t * t * t;
    if constexpr (D == 1) {
      w = s * t3 * (1.0 + 1.5 * q);
      dw = s * inv_h * (-3.0 * q) * t * t;
    } else {
      w = s * t3 * t * (1.0 + 2.0 * q);
      dw = s * inv_h * (-5.0 * q) * t3;
    }
  }
};

/// Wendland C4, support 2h.
/// 1D: 3/4 (1 - q/2)^5 (1 + 5q/2 + 2q^2);  2D/3D: sigma (1 - q/2)^6 (1 + 3q + 35/12 q^2),
/// sigma_2 = 9/(4 pi), sigma_3 = 495/(256 pi).
template <int D>
struct WendlandC4 {
  static constexpr double support = 2.0;
  static constexpr const char* name = "wendland_c4";
  static constexpr double sigma = D == 1   ? 3.0 / 4.0
                                  : D == 2 ? 9.0 / (4.0 * kernel_detail::pi)
                                           : 495.0 / (256.0 * kernel_detail::pi);
  static double w(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double s = sigma / kernel_detail::h_power<D>(h);
    const double t4 = t * t * t * t;
    if constexpr (D == 1)
      return s * t4 * t * (1.0 + 2.5 * q + 2.0 * q * q);
    else
      return s * t4 * t * t * (1.0 + 3.0 * q + 35.0 / 12.0 * q * q);
  }
  static double dw_dr(double r, double h) {
    const double q = r / h;
    if (q >= 2.0) return 0.0;
    const double t = 1.0 - 0.5 * q;
    const double s = sigma / (kernel_detail::h_power<D>(h) * h);
    const double t4 = t * t * t * t;
    if constexpr (D == 1)
      return s * (-3.5 * q) * (1.0 + 2.0 * q) * t4;
    else
      return s * (-14.0 / 3.0 * q) * (1.0 + 2.5 * q) * t4 * t;
  }
};

/// W and dW/dr in one call: the kernel's fused version where it has one.
template <class K>
inline void kernel_w_and_dw_dr(double r, double h, double& w, double& dw) {
  if constexpr (requires { K::w_and_dw_dr(r, h, w, dw); }) {
    K::w_and_dw_dr(r, h, w, dw);
  } else {
    w = K::w(r, h);
    dw = K::dw_dr(r, h);
  }
}

/// Run-time kernel choice (scene key `sph.kernel`).
enum class KernelKind { CubicSpline, QuadraticSpline, Gaussian, SuperGaussian, WendlandC2, WendlandC4 };

/// Names accepted in scene files, in KernelKind order.
inline constexpr std::string_view kernel_names[] = {"cubic_spline",   "quadratic_spline", "gaussian",
                                                    "super_gaussian", "wendland_c2",      "wendland_c4"};

/// Parse a kernel name; returns false if unknown.
inline bool parse_kernel_kind(std::string_view s, KernelKind& out) {
  for (int i = 0; i < 6; ++i)
    if (kernel_names[i] == s) {
      out = static_cast<KernelKind>(i);
      return true;
    }
  return false;
}

/// Call f(Kernel{}) with the concrete kernel type: the outer dispatch happens once,
/// the inner loops inside f are compiled per kernel.
template <int D, class F>
decltype(auto) with_kernel(KernelKind kind, F&& f) {
  switch (kind) {
    case KernelKind::CubicSpline:
      return std::forward<F>(f)(CubicSpline<D>{});
    case KernelKind::QuadraticSpline:
      return std::forward<F>(f)(QuadraticSpline<D>{});
    case KernelKind::Gaussian:
      return std::forward<F>(f)(Gaussian<D>{});
    case KernelKind::SuperGaussian:
      return std::forward<F>(f)(SuperGaussian<D>{});
    case KernelKind::WendlandC2:
      return std::forward<F>(f)(WendlandC2<D>{});
    case KernelKind::WendlandC4:
      return std::forward<F>(f)(WendlandC4<D>{});
  }
  throw std::logic_error("unknown kernel kind");
}

/// Support radius in units of h for a run-time kernel choice.
inline double kernel_support(KernelKind kind) {
  return with_kernel<2>(kind, [](auto k) { return decltype(k)::support; });
}

}  // namespace thermosph
