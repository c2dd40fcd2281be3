// Particle approximation of constant and linear fields on a lattice (1/2/3D):
// the summation interpolant reproduces a constant to kernel-sum accuracy in the
// interior; the difference-form gradient of a linear field g.x is exactly M_j g,
// M_j = sum_k V_k grad_j W_jk (r_k - r_j)^T the discrete first moment (close to I
// in the interior), and with the Randles-Libersky correction exactly g everywhere.
#include <gtest/gtest.h>

#include "sph/interpolation.hpp"
#include "sph/pair_kernel.hpp"

using namespace thermosph;

namespace {

template <int D>
struct Lattice {
  Array<Vec<D>> x;
  std::vector<double> h, volume;
  NeighbourList list;
  PairKernel<D> kernel;
  std::vector<bool> interior;
  Lattice(int per_axis, double dx, double h_factor, KernelKind kind) {
    int total = 1;
    for (int a = 0; a < D; ++a) total *= per_axis;
    const double support = kernel_support(kind) * h_factor * dx;
    for (int i = 0; i < total; ++i) {
      Vec<D> p;
      int rest = i;
      bool inside = true;
      for (int a = 0; a < D; ++a) {
        p[a] = (rest % per_axis) * dx;
        rest /= per_axis;
        inside = inside && p[a] > support && p[a] < (per_axis - 1) * dx - support;
      }
      x.push_back(p);
      interior.push_back(inside);
    }
    h.assign(total, h_factor * dx);
    double vol = 1.0;
    for (int a = 0; a < D; ++a) vol *= dx;
    volume.assign(total, vol);
    build_neighbour_list<D>(x, total, support * 1.0001, list);
    evaluate_pair_kernel<D>(kind, x, h, list, kernel);
  }
};

template <int D>
void check_fields(int per_axis, KernelKind kind, double constant_tol) {
  Lattice<D> lat(per_axis, 0.1, 1.3, kind);
  const int n = static_cast<int>(lat.x.size());
  std::vector<double> one(n, 1.0), linear(n);
  Vec<D> g;
  for (int a = 0; a < D; ++a) g[a] = 0.5 + a;
  for (int j = 0; j < n; ++j) linear[j] = 3.0 + g.dot(lat.x[j]);
  const auto c = sph_interpolate<D>(one, lat.volume, lat.list, lat.kernel);
  const auto grad = sph_gradient<D>(linear, lat.volume, lat.list, lat.kernel);
  Array<Mat<D>> corr;
  kernel_gradient_correction<D>(lat.x, lat.volume, lat.list, lat.kernel, corr);
  int checked = 0;
  for (int j = 0; j < n; ++j) {
    // Corrected gradient: exact for linear fields at every particle (to round-off).
    const Vec<D> corrected = [&] {
      Vec<D> s = Vec<D>::Zero();
      for (int e = lat.list.begin(j); e < lat.list.end(j); ++e) {
        const int k = lat.list.neighbours[e];
        s += lat.volume[k] * (linear[k] - linear[j]) * (corr[j] * lat.kernel.grad_w[e]);
      }
      return s;
    }();
    EXPECT_NEAR((corrected - g).norm(), 0.0, 1e-10) << "corrected gradient, particle " << j;
    if (!lat.interior[j]) continue;
    ++checked;
    EXPECT_NEAR(c[j], 1.0, constant_tol) << "constant field, particle " << j;
    Mat<D> moment = Mat<D>::Zero();
    for (int e = lat.list.begin(j); e < lat.list.end(j); ++e)
      moment += lat.volume[lat.list.neighbours[e]] * lat.kernel.grad_w[e] *
                (lat.x[lat.list.neighbours[e]] - lat.x[j]).transpose();
    EXPECT_NEAR((grad[j] - moment * g).norm(), 0.0, 1e-9 * g.norm()) << "uncorrected gradient, particle " << j;
    // The lattice moment deficiency at h = 1.3 dx is a few percent at most (2.2%
    // measured in 1D for the cubic spline): the uncorrected gradient is that close.
    EXPECT_LT((moment - Mat<D>::Identity()).norm(), 0.05);
    EXPECT_LT((grad[j] - g).norm(), 0.05 * g.norm());
  }
  EXPECT_GT(checked, 0);
}

}  // namespace

// Kernel-sum error on a lattice at h = 1.3 dx: measured <0.3% for the cubic spline;
// 1% bounds it in 1/2/3D without being loose enough to hide a wrong normalisation
// (a wrong constant shows up as >10%).
TEST(ParticleApproximation, ConstantAndLinear1D) { check_fields<1>(40, KernelKind::CubicSpline, 1e-2); }
TEST(ParticleApproximation, ConstantAndLinear2D) { check_fields<2>(20, KernelKind::CubicSpline, 1e-2); }
TEST(ParticleApproximation, ConstantAndLinear3D) { check_fields<3>(12, KernelKind::CubicSpline, 1e-2); }
TEST(ParticleApproximation, WendlandC2In2D) { check_fields<2>(20, KernelKind::WendlandC2, 3e-2); }
