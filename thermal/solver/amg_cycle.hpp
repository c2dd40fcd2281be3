#pragma once
// A threaded multigrid V-cycle over a hierarchy built elsewhere (BoomerAMG's
// coarsening and interpolation, copied out after its setup): hypre as Debian ships
// it runs its cycle on one thread, which made the cycle the largest serial part of
// a 1M-unknown Krylov solve.
//
// Operators A_0 ... A_{L-1} (A_0 = the system), interpolations P_l: level l+1 -> l.
// One V(1,1)-cycle for A_0 x = b from x = 0 (Briggs, Henson & McCormick 2000, ch. 3;
// Trottenberg et al. 2001, sec. 2.4):
//   pre-smooth  x_l <- x_l + M_l^{-1} (b_l - A_l x_l)        (forward sweep)
//   restrict    b_{l+1} = P_l^T (b_l - A_l x_l)
//   recurse, and on the coarsest level solve A_{L-1} x = b exactly (dense Cholesky),
//   or, when coarsening stalled and left it large (> 4000 rows), by four symmetric
//   pairs of smoother sweeps from zero
//   prolong     x_l <- x_l + P_l x_{l+1}
//   post-smooth x_l <- x_l + M_l^{-T} (b_l - A_l x_l)         (backward sweep)
// The smoother is hybrid l1 Gauss-Seidel (Baker, Falgout, Kolev & Yang, SIAM J. Sci.
// Comput. 33, 2011): the rows split into one contiguous block per thread; Gauss-Seidel
// inside a block, Jacobi between blocks, and each row's diagonal enlarged by the
// absolute values of its couplings to other blocks:
//   M = blockdiag(D_l1 + L_k),  (D_l1)_ii = a_ii + sum_{j outside block(i)} |a_ij|.
// M + M^T - A is then positive definite for A symmetric positive definite, so the
// smoother converges for any block split, and with the backward sweep (M^T) after the
// coarse correction the cycle is a symmetric positive definite preconditioner for PCG.
// The result depends on the number of blocks (threads) at a level, not on timing.
#include <memory>
#include <vector>

namespace thermosph {

/// Compressed sparse rows, 0-based, square or rectangular.
struct CsrMatrix {
  int rows = 0, cols = 0;
  std::vector<int> start;  ///< size rows + 1
  std::vector<int> column;
  std::vector<double> value;
};

class AmgCycle {
 public:
  /// operators[l] is A_l, interpolations[l] is P_l (operators.size() - 1 of them).
  /// `threads` is the largest number of smoother blocks (levels with fewer than
  /// `threaded_rows` rows use one). Throws on inconsistent shapes, a non-positive
  /// diagonal or a small coarsest operator that is not positive definite.
  AmgCycle(std::vector<CsrMatrix> operators, std::vector<CsrMatrix> interpolations, int threads, int threaded_rows);
  ~AmgCycle();
  AmgCycle(const AmgCycle&) = delete;
  AmgCycle& operator=(const AmgCycle&) = delete;

  /// z = out_scale * V(in_scale * r), elementwise; out_scale may be null (1).
  void apply(const double* r, double* z, const double* in_scale, const double* out_scale);
  /// Hand the finest operator's storage back (for the next build, which refills it);
  /// the cycle is unusable afterwards.
  CsrMatrix release_finest();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace thermosph
