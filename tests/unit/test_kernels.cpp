// Kernel normalisation (radial quadrature, 1/2/3D) and dW/dr against central
// finite differences, for every kernel.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sph/kernels.hpp"

using namespace thermosph;

namespace {

// Integral of W over R^D by composite Simpson in r with `n` intervals:
// 1D: 2 int W dr, 2D: 2 pi int r W dr, 3D: 4 pi int r^2 W dr.
template <class K, int D>
double kernel_integral(double h, int n = 20000) {
  const double rmax = K::support * h, dr = rmax / n;
  auto f = [&](double r) {
    const double w = K::w(r, h);
    if constexpr (D == 1)
      return 2.0 * w;
    else if constexpr (D == 2)
      return 2.0 * std::numbers::pi * r * w;
    else
      return 4.0 * std::numbers::pi * r * r * w;
  };
  double s = f(0.0) + f(rmax);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(i * dr);
  return s * dr / 3.0;
}

template <class K>
void check_kernel_family() {
  // Simpson on a piecewise-polynomial kernel with 20000 intervals: error far below
  // 1e-9; the Gaussians' truncation discontinuity (e^-9 ~ 1e-4 relative jump at 3h)
  // costs ~1e-9 too. 1e-8 therefore only fails on a wrong constant.
  const double h = 0.37;
  EXPECT_NEAR((kernel_integral<typename K::template at<1>, 1>(h)), 1.0, 1e-8) << K::name << " 1D";
  EXPECT_NEAR((kernel_integral<typename K::template at<2>, 2>(h)), 1.0, 1e-8) << K::name << " 2D";
  EXPECT_NEAR((kernel_integral<typename K::template at<3>, 3>(h)), 1.0, 1e-8) << K::name << " 3D";
}

template <class K>
void check_derivative(double h) {
  // Central difference with step 1e-6 h: truncation O(1e-12 h^2 W''') and round-off
  // O(1e-16 W / 1e-6 h); relative 1e-6 of the peak slope is a safe, tight bound.
  double peak = 0.0;
  for (int i = 1; i < 400; ++i) peak = std::max(peak, std::abs(K::dw_dr(i * K::support * h / 400.0, h)));
  const double step = 1e-6 * h;
  for (int i = 1; i < 400; ++i) {
    const double r = i * K::support * h / 400.0;
    if (std::abs(r - h) < 2 * step || std::abs(r - 2 * h) < 2 * step) continue;  // cubic spline knots
    const double fd = (K::w(r + step, h) - K::w(r - step, h)) / (2.0 * step);
    EXPECT_NEAR(K::dw_dr(r, h), fd, 1e-6 * peak) << K::name << " at q = " << r / h;
  }
}

#define FAMILY(Name)                           \
  struct Name##Family {                        \
    static constexpr const char* name = #Name; \
    template <int D>                           \
    using at = Name<D>;                        \
  };
FAMILY(CubicSpline)
FAMILY(QuadraticSpline)
FAMILY(Gaussian)
FAMILY(SuperGaussian)
FAMILY(WendlandC2)
FAMILY(WendlandC4)

}  // namespace

TEST(KernelNormalisation, CubicSpline) { check_kernel_family<CubicSplineFamily>(); }
TEST(KernelNormalisation, QuadraticSpline) { check_kernel_family<QuadraticSplineFamily>(); }
TEST(KernelNormalisation, Gaussian) { check_kernel_family<GaussianFamily>(); }
TEST(KernelNormalisation, SuperGaussian) { check_kernel_family<SuperGaussianFamily>(); }
TEST(KernelNormalisation, WendlandC2) { check_kernel_family<WendlandC2Family>(); }
TEST(KernelNormalisation, WendlandC4) { check_kernel_family<WendlandC4Family>(); }

TEST(KernelDerivative, AllKernelsAllDimensions) {
  for (double h : {0.01, 1.0}) {
    check_derivative<CubicSpline<1>>(h);
    check_derivative<CubicSpline<2>>(h);
    check_derivative<CubicSpline<3>>(h);
    check_derivative<QuadraticSpline<1>>(h);
    check_derivative<QuadraticSpline<2>>(h);
    check_derivative<QuadraticSpline<3>>(h);
    check_derivative<Gaussian<1>>(h);
    check_derivative<Gaussian<2>>(h);
    check_derivative<Gaussian<3>>(h);
    check_derivative<SuperGaussian<1>>(h);
    check_derivative<SuperGaussian<2>>(h);
    check_derivative<SuperGaussian<3>>(h);
    check_derivative<WendlandC2<1>>(h);
    check_derivative<WendlandC2<2>>(h);
    check_derivative<WendlandC2<3>>(h);
    check_derivative<WendlandC4<1>>(h);
    check_derivative<WendlandC4<2>>(h);
    check_derivative<WendlandC4<3>>(h);
  }
}

TEST(KernelProperties, CompactSupportAndMonotoneProfiles) {
  // Zero at and beyond the support; cubic, quadratic and Wendland decrease monotonically.
  EXPECT_EQ(CubicSpline<2>::w(2.0, 1.0), 0.0);
  EXPECT_EQ(WendlandC4<3>::w(2.0001, 1.0), 0.0);
  EXPECT_EQ(Gaussian<2>::w(3.0, 1.0), 0.0);
  for (int i = 1; i < 200; ++i) {
    const double r = i * 0.01;
    EXPECT_LT(QuadraticSpline<2>::dw_dr(r, 1.0), 0.0);
    EXPECT_LE(WendlandC2<2>::dw_dr(r, 1.0), 0.0);
    EXPECT_LE(CubicSpline<3>::dw_dr(r, 1.0), 0.0);
  }
}

TEST(KernelDispatch, NamesRoundTrip) {
  for (int i = 0; i < 6; ++i) {
    KernelKind k;
    ASSERT_TRUE(parse_kernel_kind(kernel_names[i], k));
    EXPECT_EQ(static_cast<int>(k), i);
  }
  KernelKind k;
  EXPECT_FALSE(parse_kernel_kind("cubic", k));
  EXPECT_DOUBLE_EQ(kernel_support(KernelKind::Gaussian), 3.0);
  EXPECT_DOUBLE_EQ(kernel_support(KernelKind::WendlandC2), 2.0);
}
