#pragma once
// Kernel values cached per neighbour-list entry, evaluated once per step and
// shared by every physics pass (mechanics and heat conduction):
//   w[e]      = W(|r_jk|, hbar_jk),
//   grad_w[e] = grad_j W_jk = r_jk / |r_jk| dW/dr   (w.r.t. r_j, r_jk = r_j - r_k),
// with hbar_jk = (h_j + h_k)/2 so that grad_j W_jk = -grad_k W_kj exactly.
#include "sph/kernels.hpp"
#include "sph/neighbour_list.hpp"

namespace thermosph {

template <int D>
struct PairKernel {
  std::vector<double> w;       ///< per entry, 1/m^D
  Array<Vec<D>> grad_w;        ///< per entry, 1/m^(D+1)
  std::vector<double> w_self;  ///< W(0, h_j) per row, 1/m^D
  double support = 2.0;        ///< kernel support in units of h
  /// False while only the upper (half-list) entries are current: a pass that evaluates
  /// the kernel inside its half-list loop writes those only. complete_lower_entries()
  /// fills the rest before any pass that walks the full list reads them.
  bool lower_current = true;
  /// Per row j, its upper entries within the support (W_jk > 0), in list order:
  /// active[upper[j] .. active_end[j]). The Verlet skin's entries (W = grad W = 0, so
  /// every pair term is exactly zero) are left out of the half-list pair passes.
  std::vector<int> active;
  std::vector<int> active_end;
};

/// Compact the entries [begin, end) with w[e] != 0 into active[begin ..), without a
/// branch; returns the end of the compacted run. Every kernel is positive inside its
/// support and exactly 0 (with its gradient) beyond it.
inline int compact_supported_entries(const double* w, int begin, int end, int* active) {
  int last = begin;
  for (int e = begin; e < end; ++e) {
    active[last] = e;
    last += w[e] != 0.0;
  }
  return last;
}

/// Evaluate W and grad W for all entries of `list` (rows are real particles), and the
/// rows' supported upper entries (PairKernel::active).
template <int D>
void evaluate_pair_kernel(KernelKind kind, const Array<Vec<D>>& x, const std::vector<double>& h,
                          const NeighbourList& list, PairKernel<D>& out);

/// W_jk and grad_j W_jk for the entries [begin, end) of row j, with hbar = (h_j + h_k)/2,
/// into w[e] and grad_w[e D + a]. The one loop every kernel evaluation goes through
/// (the full cache, the fused velocity-gradient pass, a restart), so that all of them
/// give the same bits. Every kernel is exactly 0 beyond its support: no branch.
template <int D, typename K>
void evaluate_row_kernel(const double* x_j, double h_j, const int* neighbours, const double* x, const double* h,
                         int begin, int end, double* w, double* grad_w);

/// Fill each lower entry (k, j) from its upper partner (j, k): W symmetric, grad W
/// antisymmetric. No-op when they are current.
template <int D>
void complete_lower_entries(const NeighbourList& list, PairKernel<D>& kernel);

/// First-order kernel-gradient correction (Randles & Libersky 1996; Bonet & Lok 1999):
///   M_j = sum_k V_k grad_j W_jk (r_k - r_j)^T,  L_j = M_j^{-1},
/// so that sum_k V_k (f_k - f_j) L_j grad_j W_jk is exact for linear f. Rows whose
/// M_j is near-singular (|det| below 1e-3 of the lattice value) keep L_j = I.
template <int D>
void kernel_gradient_correction(const Array<Vec<D>>& x, const std::vector<double>& volume, const NeighbourList& list,
                                const PairKernel<D>& kernel, Array<Mat<D>>& correction);

}  // namespace thermosph
