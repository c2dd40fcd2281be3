#include "thermal/heat_integrator.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "sph/errors.hpp"

namespace thermosph {

std::string heat_solver_name(const HeatSolverOptions& o) {
  const std::string preconditioner = o.preconditioner == HeatPreconditioner::Jacobi ? ", Jacobi-preconditioned)"
                                     : o.preconditioner == HeatPreconditioner::Amg  ? ", BoomerAMG-preconditioned)"
                                                                                    : ")";
  switch (o.kind) {
    case HeatSolverKind::Auto:
      return "automatic choice (unresolved)";
    case HeatSolverKind::CvodeKlu:
      return "CVODE BDF + Newton + KLU (sparse direct LU)";
    case HeatSolverKind::CvodeCholmod:
      return "CVODE BDF + Newton + CHOLMOD (supernodal Cholesky of W - gamma K)";
    case HeatSolverKind::CvodeSpgmr:
      return "CVODE BDF + Newton + SPGMR (matrix-free" + preconditioner;
    case HeatSolverKind::CvodePcg:
      return "CVODE BDF + Newton + PCG (matrix-free, symmetrised state" + preconditioner;
    case HeatSolverKind::Explicit:
      return "explicit (forward Euler at its stability limit)";
  }
  return "?";
}

ResolvedHeatSolver resolve_heat_solver(const HeatSolverOptions& options, const HeatProblemFacts& facts) {
  ResolvedHeatSolver r{options, "chosen in the scene"};
  if (options.kind != HeatSolverKind::Auto) return r;
  // Crossovers measured by bench/heat_scaling.py (README, "Heat solvers").
  r.options.kind = HeatSolverKind::CvodePcg;
  r.options.preconditioner = HeatPreconditioner::Amg;
  r.reason = "auto: placeholder";
  (void)facts;
  return r;
}

ExplicitHeatIntegrator::ExplicitHeatIntegrator(HeatSystem& system, const HeatSolverOptions& options, double t0)
    : system_(system), options_(options), t_(t0) {}

void ExplicitHeatIntegrator::advance_to(double t_out, double* temperature) {
  const int n = system_.size();
  std::vector<double> rate(n);
  long taken = 0;
  // Stability: forward Euler needs dt |lambda| <= 2 for every eigenvalue of L; the
  // Gershgorin (column-sum) bound is >= |lambda_max|, so safety <= 1 is stable.
  // Evaluated once per call (a temperature-dependent L changes slowly).
  double spectral = 0.0;
  {
    const SparseMatrixCsc& l = system_.jacobian(t_, temperature);
    ++stats_.jacobian_evaluations;
    for (int j = 0; j < l.outerSize(); ++j) {
      double s = 0.0;
      for (SparseMatrixCsc::InnerIterator it(l, j); it; ++it) s += std::abs(it.value());
      spectral = std::max(spectral, s);
    }
  }
  while (t_ < t_out * (1.0 - 1e-14)) {
    double dt = spectral > 0.0 ? options_.explicit_safety * 2.0 / spectral : t_out - t_;
    dt = std::min(dt, t_out - t_);
    system_.rhs(t_, temperature, rate.data());
    ++stats_.rhs_evaluations;
    for (int i = 0; i < n; ++i) temperature[i] += dt * rate[i];
    t_ += dt;
    ++stats_.steps;
    stats_.last_step = dt;
    if (++taken > options_.max_steps)
      throw SolverError("explicit heat integrator: more than thermal.max_steps = " +
                        std::to_string(options_.max_steps) + " steps to reach t = " + std::to_string(t_out) + " s");
  }
}

}  // namespace thermosph
