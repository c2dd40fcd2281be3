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

bool needs_symmetric_weights(const HeatSolverOptions& o) {
  return o.kind == HeatSolverKind::CvodeCholmod || o.kind == HeatSolverKind::CvodePcg ||
         (o.kind == HeatSolverKind::CvodeSpgmr && o.preconditioner == HeatPreconditioner::Amg);
}

ResolvedHeatSolver resolve_heat_solver(const HeatSolverOptions& options, const HeatProblemFacts& facts) {
  ResolvedHeatSolver r{options, "chosen in the scene"};
  if (options.kind != HeatSolverKind::Auto) return r;
  // Crossovers measured by bench/heat_scaling.py and bench/coupled_cost.py (README,
  // "Heat solvers"). PCG on the symmetrised state in every case: valid for any mix
  // of materials, and in these measurements never slower than SPGMR.
  r.options.kind = HeatSolverKind::CvodePcg;
  // 2D: Jacobi-PCG won at 10k (0.46 s against AMG-PCG 0.70 s, heat_plate), AMG-PCG
  // at 100k (9.1 s against 22 s at matched error). 3D (unit cube): Jacobi-PCG won
  // at 10k and 100k (1.6 s against 8.7 s: AMG's setup on ~80-entry rows costs 0.9 s).
  const long small = facts.dimension == 3 ? 200'000 : 30'000;
  if (!facts.symmetric) {
    r.options.kind = HeatSolverKind::CvodeSpgmr;
    r.options.preconditioner = HeatPreconditioner::Jacobi;
    r.reason = "auto: the operator is unsymmetric (fixed-temperature particles), so GMRES with Jacobi";
  } else if (facts.pattern_changes) {
    r.options.preconditioner = HeatPreconditioner::Jacobi;
    r.reason =
        "auto: coupled run, CVODE restarts every coupling interval on a new matrix, so a factorisation or "
        "AMG hierarchy would be rebuilt each interval; Jacobi-PCG costs least there";
  } else if (facts.unknowns < small) {
    r.options.preconditioner = HeatPreconditioner::Jacobi;
    r.reason = "auto: " + std::to_string(facts.unknowns) + " unknowns < " + std::to_string(small) +
               ", where Jacobi-PCG beats AMG's setup cost";
  } else {
    r.options.preconditioner = HeatPreconditioner::Amg;
    r.reason = "auto: " + std::to_string(facts.unknowns) + " unknowns >= " + std::to_string(small) +
               ", where Jacobi's iteration count grows and one BoomerAMG V-cycle per iteration pays";
  }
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
