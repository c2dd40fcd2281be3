#pragma once
// Algebraic multigrid for CVODE's Newton systems of the heat equation: hypre's
// BoomerAMG (classical Ruge-Stueben AMG) builds the hierarchy, our threaded V-cycle
// (amg_cycle.hpp) runs it, one cycle per preconditioner solve (Debian's hypre is
// built without OpenMP: its own cycle ran on one thread). The fine matrix is handed
// to hypre as borrowed CSR arrays, no IJ assembly; the coarse levels are copied out
// after the setup and hypre's objects freed.
// Included only by solver/*.cpp; the header does not include hypre (pimpl).
//
// The Newton matrix is A = I - gamma J, J = W^{-1} K (W = diag(m c), K symmetric,
// HeatSystem::symmetric_weights). The hierarchy is built on the symmetric positive
// definite M-matrix B = W - gamma K = W A, for which classical AMG is designed
// (Ruge & Stueben 1987; Henson & Yang 2002 for BoomerAMG). Then
//   state T (SPGMR):                   A^{-1} r   = B^{-1} W r
//   symmetrised state u = W^{1/2} T:  A_s^{-1} r = W^{1/2} B^{-1} W^{1/2} r
// with B^{-1} replaced by one V-cycle with a symmetric smoother (hybrid l1
// Gauss-Seidel, one block per thread, forward down, backward up), so the
// preconditioner is symmetric positive definite, as PCG requires.
#include <cstdint>
#include <memory>
#include <vector>

#include "thermal/conduction_operator.hpp"

namespace thermosph {

struct AmgStats {
  long setups = 0, retargets = 0, applications = 0;
  double setup_seconds = 0.0, retarget_seconds = 0.0, apply_seconds = 0.0;
};

class AmgPreconditioner {
 public:
  /// `dimension` sets the strength threshold (0.25 in 2D, 0.5 in 3D, hypre's advice).
  explicit AmgPreconditioner(int dimension, int aggressive_levels = 0);
  ~AmgPreconditioner();
  AmgPreconditioner(const AmgPreconditioner&) = delete;
  AmgPreconditioner& operator=(const AmgPreconditioner&) = delete;

  /// Build the hierarchy of B = W (I - gamma J): hypre's coarsening and
  /// interpolations P_l, and the Galerkin operators A_l = P^T A_{l-1} P.
  void setup(const SparseMatrixCsc& jacobian, const std::vector<double>& weights, double gamma);
  /// The same J and W (the Jacobian values unchanged since setup), a new gamma: the
  /// interpolations kept, every level's operator the exact Galerkin operator of
  /// B(gamma), from A_l(gamma) = W_l - gamma K_l (no hypre call; a fraction of a
  /// setup's cost).
  void retarget(const SparseMatrixCsc& jacobian, const std::vector<double>& weights, double gamma);
  /// z = out_scale * B^{-1} (in_scale * r), elementwise scales, B^{-1} one V-cycle:
  /// state T: in_scale = W, no out_scale (A^{-1} = B^{-1} W); symmetrised state:
  /// in_scale = out_scale = W^{1/2}. The caller owns the scales (no copies here).
  void apply(const double* r, double* z, const double* in_scale, const double* out_scale);
  /// The matrix changed (restart): the next setup builds a new hierarchy.
  void invalidate() { ready_ = false; }
  /// Counters restart with the integrator's (CVodeReInit zeroes CVODE's).
  void reset_stats() { stats_ = AmgStats{}; }
  double gamma() const { return gamma_; }              ///< the operators' gamma
  double built_gamma() const { return built_gamma_; }  ///< the interpolations' gamma (last setup)
  bool ready() const { return ready_; }
  const AmgStats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double gamma_ = 0.0, built_gamma_ = 0.0;
  bool ready_ = false;
  AmgStats stats_;
};

}  // namespace thermosph
