#pragma once
// A SUNDIALS linear solver (type DIRECT) for CVODE's Newton matrix of the heat
// system, on CHOLMOD's supernodal Cholesky. Included only by solver/*.cpp.
//
// CVODE hands the solver A = I - gamma J, J = W^{-1} K: the conduction matrix,
// W = diag(m c) > 0 and K symmetric negative semi-definite (HeatSystem::
// symmetric_weights). A is not symmetric for mixed materials, but
//   B = W A = W - gamma K
// is symmetric positive definite, so A x = b is solved as B x = W b by a Cholesky
// factorisation L L^T = P B P^T (P: CHOLMOD's fill-reducing ordering, nested
// dissection by METIS for these lattice-like graphs). The symbolic analysis (ordering,
// elimination tree, supernodes) is kept while the system's sparsity pattern version
// holds; each CVODE setup is one numeric refactorisation.
#include <sundials/sundials_linearsolver.h>

#include <cstdint>
#include <exception>
#include <memory>
#include <vector>

namespace thermosph {

class HeatSystem;

struct CholmodStats {
  long analyses = 0, factorisations = 0, solves = 0;
  double analyse_seconds = 0.0, factorise_seconds = 0.0, solve_seconds = 0.0;
  double factor_nonzeros = 0.0;  ///< nnz(L) of the current factor
  double factor_flops = 0.0;     ///< floating-point operations of one factorisation
};

class CholmodNewtonSolver {
 public:
  /// `weights` (W, refreshed by the integrator on restarts) must outlive the solver.
  CholmodNewtonSolver(SUNContext context, HeatSystem& system, const std::vector<double>& weights);
  ~CholmodNewtonSolver();
  CholmodNewtonSolver(const CholmodNewtonSolver&) = delete;
  CholmodNewtonSolver& operator=(const CholmodNewtonSolver&) = delete;

  /// The SUNDIALS handle to give CVodeSetLinearSolver (owned by this object).
  SUNLinearSolver get() const { return handle_; }
  const CholmodStats& stats() const { return stats_; }
  /// Counters restart with the integrator's (CVodeReInit zeroes CVODE's); the
  /// number of analyses describes the solver's life and stays.
  void reset_stats() {
    CholmodStats kept;
    kept.analyses = stats_.analyses;
    kept.factor_nonzeros = stats_.factor_nonzeros;
    kept.factor_flops = stats_.factor_flops;
    stats_ = kept;
  }
  /// An exception thrown inside a SUNDIALS callback, rethrown by the integrator.
  void rethrow_error();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SUNLinearSolver handle_ = nullptr;
  CholmodStats stats_;
  std::exception_ptr error_;

  static int setup(SUNLinearSolver s, SUNMatrix a);
  static int solve(SUNLinearSolver s, SUNMatrix a, N_Vector x, N_Vector b, realtype tol);
};

}  // namespace thermosph
