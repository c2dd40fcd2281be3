#pragma once
// CVODE (SUNDIALS 6) for the heat equation: BDF, Newton iteration, the
// user-supplied sparse Jacobian (the conduction matrix) with SuiteSparse KLU or our
// CHOLMOD solver of W (I - gamma J) (cholmod_newton_solver.hpp), or a matrix-free
// Krylov solver (SPGMR, PCG) whose J v products use the same matrix, preconditioned
// by Jacobi or a BoomerAMG V-cycle (amg_preconditioner.hpp).
// This header does not include SUNDIALS (pimpl); only solver/*.cpp do.
#include <memory>

#include "thermal/heat_integrator.hpp"

namespace thermosph {

class CvodeHeatIntegrator final : public HeatIntegrator {
 public:
  /// Throws std::runtime_error naming the failing SUNDIALS call and its flag.
  CvodeHeatIntegrator(HeatSystem& system, const HeatSolverOptions& options, double t0, const double* temperature);
  ~CvodeHeatIntegrator() override;
  CvodeHeatIntegrator(CvodeHeatIntegrator&&) noexcept;
  CvodeHeatIntegrator& operator=(CvodeHeatIntegrator&&) noexcept;
  CvodeHeatIntegrator(const CvodeHeatIntegrator&) = delete;
  CvodeHeatIntegrator& operator=(const CvodeHeatIntegrator&) = delete;

  void advance_to(double t_out, double* temperature) override;
  /// CVodeReInit; with KLU also SUNLinSol_KLUReInit when the pattern changed
  /// (otherwise KLU would reuse a stale symbolic factorisation); CHOLMOD analyses
  /// a new pattern at its next setup; the AMG hierarchy is rebuilt.
  void restart(double t, const double* temperature) override;
  HeatSolverStats stats() const override;
  std::string name() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace thermosph
