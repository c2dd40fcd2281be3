#include "sph/pair_kernel.hpp"

#include <algorithm>
#include <cmath>

#include "sph/thread_team.hpp"

namespace thermosph {

template <int D, typename K>
void evaluate_row_kernel(const double* x_j, double h_j, const int* neighbours, const double* x, const double* h,
                         int begin, int end, double* w, double* grad_w) {
  // In chunks: the partners' values first, gathered by scalar loads into unit-stride
  // local arrays, then the kernel on those in full-width vectors. Vectorised over the
  // neighbour indices directly, GCC 12 built each vector of 4 from two 2-lane halves
  // with scalar inserts; gathered first, the kernel loop is 4% faster (bar_wall, the
  // kernel + velocity-gradient pass, 1 thread: 111-113 against 116-118 ns). Not the same
  // bits: the lanes contract r^2 into FMAs differently (bar_wall's summary moves by 1e-14).
  constexpr int chunk = 32;
  alignas(64) double r[D][chunk], hbar[chunk];
  for (int e0 = begin; e0 < end; e0 += chunk) {
    const int len = std::min(chunk, end - e0);
    for (int i = 0; i < len; ++i) {
      const int k = neighbours[e0 + i];
      for (int a = 0; a < D; ++a) r[a][i] = x_j[a] - x[static_cast<std::size_t>(k) * D + a];
      hbar[i] = 0.5 * (h_j + h[k]);
    }
#pragma omp simd
    for (int i = 0; i < len; ++i) {
      double r2 = 0.0;
      for (int a = 0; a < D; ++a) r2 += r[a][i] * r[a][i];
      const double dist = std::sqrt(r2);
      double wv, dw;
      kernel_w_and_dw_dr<K>(dist, hbar[i], wv, dw);
      const double f = r2 > 0.0 ? dw / dist : 0.0;
      w[e0 + i] = wv;
      for (int a = 0; a < D; ++a) grad_w[static_cast<std::size_t>(e0 + i) * D + a] = r[a][i] * f;
    }
  }
}

template <int D>
void evaluate_pair_kernel(KernelKind kind, const Array<Vec<D>>& x, const std::vector<double>& h,
                          const NeighbourList& list, PairKernel<D>& out) {
  const int rows = list.rows();
  out.w.resize(list.entries());
  out.grad_w.resize(list.entries());
  out.w_self.resize(rows);
  out.active.resize(list.entries());
  out.active_end.resize(rows);
  with_kernel<D>(kind, [&](auto kernel) {
    using K = decltype(kernel);
    out.support = K::support;
    // Half list: each pair (j, k > j) is evaluated once, then written to its mirror
    // entry (W symmetric, grad W antisymmetric, exactly).
    parallel_blocks(rows, 0, [&](int begin, int end) {
      for (int j = begin; j < end; ++j) {
        out.w_self[j] = K::w(0.0, h[j]);
        evaluate_row_kernel<D, K>(x[j].data(), h[j], list.neighbours.data(), x.data()->data(), h.data(), list.upper[j],
                                  list.end(j), out.w.data(), out.grad_w.data()->data());
        out.active_end[j] = compact_supported_entries(out.w.data(), list.upper[j], list.end(j), out.active.data());
      }
    });
  });
  out.lower_current = false;
  complete_lower_entries(list, out);
}

template <int D>
void complete_lower_entries(const NeighbourList& list, PairKernel<D>& kernel) {
  if (kernel.lower_current) return;
  const int rows = list.rows();
  parallel_blocks(rows, 0, [&](int begin, int end) {
    for (int j = begin; j < end; ++j)
      for (int e = list.upper[j]; e < list.end(j); ++e) {
        const int m = list.mirror[e];
        if (m < 0) continue;
        kernel.w[m] = kernel.w[e];
        kernel.grad_w[m] = -kernel.grad_w[e];
      }
    kernel.lower_current = true;
  });
}

template <int D>
void kernel_gradient_correction(const Array<Vec<D>>& x, const std::vector<double>& volume, const NeighbourList& list,
                                const PairKernel<D>& kernel, Array<Mat<D>>& correction) {
  const int rows = list.rows();
  correction.resize(rows);
  parallel_blocks(rows, 0, [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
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
  });
}

#define THERMOSPH_ROW_KERNEL(D, K)                                                                                 \
  template void evaluate_row_kernel<D, K<D>>(const double*, double, const int*, const double*, const double*, int, \
                                             int, double*, double*);
#define THERMOSPH_ROW_KERNELS(D)           \
  THERMOSPH_ROW_KERNEL(D, CubicSpline)     \
  THERMOSPH_ROW_KERNEL(D, QuadraticSpline) \
  THERMOSPH_ROW_KERNEL(D, Gaussian)        \
  THERMOSPH_ROW_KERNEL(D, SuperGaussian)   \
  THERMOSPH_ROW_KERNEL(D, WendlandC2)      \
  THERMOSPH_ROW_KERNEL(D, WendlandC4)
THERMOSPH_ROW_KERNELS(1)
THERMOSPH_ROW_KERNELS(2)
THERMOSPH_ROW_KERNELS(3)
#undef THERMOSPH_ROW_KERNELS
#undef THERMOSPH_ROW_KERNEL
template void evaluate_pair_kernel<1>(KernelKind, const Array<Vec<1>>&, const std::vector<double>&,
                                      const NeighbourList&, PairKernel<1>&);
template void evaluate_pair_kernel<2>(KernelKind, const Array<Vec<2>>&, const std::vector<double>&,
                                      const NeighbourList&, PairKernel<2>&);
template void evaluate_pair_kernel<3>(KernelKind, const Array<Vec<3>>&, const std::vector<double>&,
                                      const NeighbourList&, PairKernel<3>&);
template void complete_lower_entries<1>(const NeighbourList&, PairKernel<1>&);
template void complete_lower_entries<2>(const NeighbourList&, PairKernel<2>&);
template void complete_lower_entries<3>(const NeighbourList&, PairKernel<3>&);
template void kernel_gradient_correction<1>(const Array<Vec<1>>&, const std::vector<double>&, const NeighbourList&,
                                            const PairKernel<1>&, Array<Mat<1>>&);
template void kernel_gradient_correction<2>(const Array<Vec<2>>&, const std::vector<double>&, const NeighbourList&,
                                            const PairKernel<2>&, Array<Mat<2>>&);
template void kernel_gradient_correction<3>(const Array<Vec<3>>&, const std::vector<double>&, const NeighbourList&,
                                            const PairKernel<3>&, Array<Mat<3>>&);

}  // namespace thermosph
