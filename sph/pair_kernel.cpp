#include "sph/pair_kernel.hpp"

#include <cmath>

namespace thermosph {

template <int D>
void evaluate_pair_kernel(KernelKind kind, const Array<Vec<D>>& x, const std::vector<double>& h,
                          const NeighbourList& list, PairKernel<D>& out) {
  const int rows = list.rows();
  out.w.resize(list.entries());
  out.grad_w.resize(list.entries());
  out.w_self.resize(rows);
  with_kernel<D>(kind, [&](auto kernel) {
    using K = decltype(kernel);
    out.support = K::support;
    // Half list: each pair (j, k > j) is evaluated once and written to both its
    // entries (W symmetric, grad W antisymmetric, exactly). Every lower entry has
    // exactly one upper partner, so the scattered writes never collide.
#pragma omp parallel for schedule(static)
    for (int j = 0; j < rows; ++j) {
      out.w_self[j] = K::w(0.0, h[j]);
      for (int e = list.upper[j]; e < list.end(j); ++e) {
        const int k = list.neighbours[e];
        // Scalar components: Eigen temporaries here compiled to stack round trips.
        double r[D], r2 = 0.0;
        for (int a = 0; a < D; ++a) {
          r[a] = x[j][a] - x[k][a];
          r2 += r[a] * r[a];
        }
        const double hbar = 0.5 * (h[j] + h[k]);
        const double reach = K::support * hbar;
        double w = 0.0, dw = 0.0, dist = 0.0;
        if (r2 < reach * reach) {  // else listed through the Verlet skin only
          dist = std::sqrt(r2);
          kernel_w_and_dw_dr<K>(dist, hbar, w, dw);
        }
        const double f = dist > 0.0 ? dw / dist : 0.0;
        out.w[e] = w;
        for (int a = 0; a < D; ++a) out.grad_w[e][a] = r[a] * f;
        const int m = list.mirror[e];
        if (m >= 0) {
          out.w[m] = w;
          for (int a = 0; a < D; ++a) out.grad_w[m][a] = -r[a] * f;
        }
      }
    }
  });
}

template <int D>
void kernel_gradient_correction(const Array<Vec<D>>& x, const std::vector<double>& volume, const NeighbourList& list,
                                const PairKernel<D>& kernel, Array<Mat<D>>& correction) {
  const int rows = list.rows();
  correction.resize(rows);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < rows; ++j) {
    Mat<D> m = Mat<D>::Zero();
    for (int e = list.begin(j); e < list.end(j); ++e) {
      const int k = list.neighbours[e];
      m += volume[k] * kernel.grad_w[e] * (x[k] - x[j]).transpose();
    }
    // For a full lattice neighbourhood M = I; a free surface halves the relevant
    // eigenvalue. Below 1e-3 the inverse would amplify noise: leave uncorrected.
    const double det = m.determinant();
    correction[j] = std::abs(det) > 1e-3 ? Mat<D>(m.inverse()) : Mat<D>::Identity();
  }
}

template void evaluate_pair_kernel<1>(KernelKind, const Array<Vec<1>>&, const std::vector<double>&,
                                      const NeighbourList&, PairKernel<1>&);
template void evaluate_pair_kernel<2>(KernelKind, const Array<Vec<2>>&, const std::vector<double>&,
                                      const NeighbourList&, PairKernel<2>&);
template void evaluate_pair_kernel<3>(KernelKind, const Array<Vec<3>>&, const std::vector<double>&,
                                      const NeighbourList&, PairKernel<3>&);
template void kernel_gradient_correction<1>(const Array<Vec<1>>&, const std::vector<double>&, const NeighbourList&,
                                            const PairKernel<1>&, Array<Mat<1>>&);
template void kernel_gradient_correction<2>(const Array<Vec<2>>&, const std::vector<double>&, const NeighbourList&,
                                            const PairKernel<2>&, Array<Mat<2>>&);
template void kernel_gradient_correction<3>(const Array<Vec<3>>&, const std::vector<double>&, const NeighbourList&,
                                            const PairKernel<3>&, Array<Mat<3>>&);

}  // namespace thermosph
