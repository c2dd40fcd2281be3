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
};

/// Evaluate W and grad W for all entries of `list` (rows are real particles).
template <int D>
void evaluate_pair_kernel(KernelKind kind, const Array<Vec<D>>& x, const std::vector<double>& h,
                          const NeighbourList& list, PairKernel<D>& out);

/// First-order kernel-gradient correction (Randles & Libersky 1996; Bonet & Lok 1999):
///   M_j = sum_k V_k grad_j W_jk (r_k - r_j)^T,  L_j = M_j^{-1},
/// so that sum_k V_k (f_k - f_j) L_j grad_j W_jk is exact for linear f. Rows whose
/// M_j is near-singular (|det| below 1e-3 of the lattice value) keep L_j = I.
template <int D>
void kernel_gradient_correction(const Array<Vec<D>>& x, const std::vector<double>& volume, const NeighbourList& list,
                                const PairKernel<D>& kernel, Array<Mat<D>>& correction);

}  // namespace thermosph
