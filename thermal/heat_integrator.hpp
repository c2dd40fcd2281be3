#pragma once
// Time integration of the heat equation T' = f(t, T) = L(T) T + b(t): the
// interface the coupling and the thermal-only runner use. Implementations:
// CVODE (BDF + Newton; KLU, CHOLMOD, or PCG/SPGMR with Jacobi or BoomerAMG) in
// solver/, and an explicit forward-Euler integrator at its stability limit.
#include <memory>
#include <string>
#include <vector>

#include "thermal/conduction_operator.hpp"

namespace thermosph {

/// The ODE system a heat integrator advances.
class HeatSystem {
 public:
  virtual ~HeatSystem() = default;
  virtual int size() const = 0;
  /// Spatial dimension of the particles (1, 2 or 3): AMG's strength threshold and
  /// the automatic solver choice depend on it.
  virtual int dimension() const = 0;
  /// dT/dt at (t, T).
  virtual void rhs(double t, const double* temperature, double* rate) = 0;
  /// d f / d T at (t, T): the conduction matrix, reassembled if it depends on T.
  virtual const SparseMatrixCsc& jacobian(double t, const double* temperature) = 0;
  /// Version of the Jacobian's sparsity pattern: it changes whenever the pattern
  /// does (neighbour-list rebuild). A direct solver compares it with the version
  /// it analysed, so a stale symbolic factorisation is never reused.
  virtual std::uint64_t pattern_version() const { return 0; }
  /// Version of the Jacobian's values: changes whenever they may have (each
  /// assembly); 0 = not tracked. A preconditioner built on a version that still
  /// holds is current, whatever CVODE's Jacobian-age heuristic says.
  virtual std::uint64_t values_version() const { return 0; }
  /// Weights w_j > 0 such that diag(w) J is symmetric (the conduction operator:
  /// w_j = m_j c_j, for any mix of materials), or false if the system has none.
  /// PCG integrates the scaled state u = W^{1/2} T, whose Jacobian
  /// W^{1/2} J W^{-1/2} is symmetric, with the absolute tolerance scaled alike.
  virtual bool symmetric_weights(std::vector<double>& /*weights*/) const { return false; }
};

/// Auto is resolved before an integrator is made (resolve_heat_solver).
enum class HeatSolverKind { Auto, CvodeKlu, CvodeCholmod, CvodeSpgmr, CvodePcg, Explicit };
/// Preconditioner of the Krylov solvers: none, Jacobi diag(I - gamma J), or one
/// BoomerAMG V-cycle on W (I - gamma J) (solver/amg_preconditioner.hpp).
enum class HeatPreconditioner { None, Jacobi, Amg };

/// Validated scene parameters (scene table [thermal]).
struct HeatSolverOptions {
  HeatSolverKind kind = HeatSolverKind::CvodeKlu;
  HeatPreconditioner preconditioner = HeatPreconditioner::Jacobi;  ///< Krylov solvers
  double relative_tolerance = 1e-6;
  double absolute_tolerance = 1e-6;  ///< K
  int max_order = 5;                 ///< BDF order 1..5
  long max_steps = 1'000'000;        ///< per advance_to call
  int krylov_dimension = 20;         ///< SPGMR/PCG maximum Krylov subspace
  double explicit_safety = 0.9;      ///< dt = safety * 2 / spectral bound of L
  long setup_frequency = 20;         ///< CVODE: refactor I - gamma J at least every N steps (CVODE default 20)
  double delta_gamma_max = 0.3;      ///< CVODE: refactor when gamma changed by more than this fraction (default 0.3)
  int klu_ordering = 0;              ///< KLU fill-reducing ordering: 0 AMD, 1 COLAMD
  /// AMG: the interpolations are built for the Newton matrix at amg_build_factor x
  /// gamma (a stiffer one: its interpolation serves every smaller gamma), ...
  double amg_build_factor = 10.0;
  /// ... and kept while |gamma / gamma_build - 1| stays below this and the Jacobian is
  /// current; the coarse operators follow every gamma exactly (AmgPreconditioner::retarget).
  double amg_gamma_tolerance = 2.0;
  /// AMG: levels of aggressive coarsening (hypre AggNumLevels): cheaper hierarchy
  /// and cycle, more iterations.
  int amg_aggressive_levels = 0;
  /// AMG: precondition with Jacobi while gamma max_j |J_jj| is below this (the
  /// Newton matrix is then close to its diagonal); 0 = AMG always.
  double amg_min_stiffness = 25.0;
};

/// Solver statistics, as CVODE counts them (the explicit integrator fills steps and rhs).
struct HeatSolverStats {
  long steps = 0, rhs_evaluations = 0, jacobian_evaluations = 0, linear_setups = 0;
  long nonlinear_iterations = 0, linear_iterations = 0;
  long error_test_failures = 0, nonlinear_convergence_failures = 0, linear_convergence_failures = 0;
  long reinitialisations = 0;
  long symbolic_analyses = 0;           ///< KLU/CHOLMOD symbolic factorisations (first setup + pattern changes)
  long factorisations = 0;              ///< CHOLMOD numeric factorisations / AMG hierarchy builds
  double factorisation_seconds = 0.0;   ///< their wall time (CHOLMOD: analysis included)
  long retargets = 0;                   ///< AMG: coarse operators recomputed for a new gamma (no rebuild)
  double retarget_seconds = 0.0;        ///< their wall time
  long preconditioner_solves = 0;       ///< AMG V-cycles applied
  double preconditioner_seconds = 0.0;  ///< their wall time
  double last_step = 0.0;               ///< s

  /// Add the counters of a later integrator run (CVodeReInit zeroes CVODE's own);
  /// the counts that describe the current integrator (re-initialisations, symbolic
  /// analyses, last step) are taken from `later`.
  HeatSolverStats& accumulate(const HeatSolverStats& later) {
    steps += later.steps;
    rhs_evaluations += later.rhs_evaluations;
    jacobian_evaluations += later.jacobian_evaluations;
    linear_setups += later.linear_setups;
    nonlinear_iterations += later.nonlinear_iterations;
    linear_iterations += later.linear_iterations;
    error_test_failures += later.error_test_failures;
    nonlinear_convergence_failures += later.nonlinear_convergence_failures;
    linear_convergence_failures += later.linear_convergence_failures;
    factorisations += later.factorisations;
    factorisation_seconds += later.factorisation_seconds;
    retargets += later.retargets;
    retarget_seconds += later.retarget_seconds;
    preconditioner_solves += later.preconditioner_solves;
    preconditioner_seconds += later.preconditioner_seconds;
    reinitialisations = later.reinitialisations;
    symbolic_analyses = later.symbolic_analyses;
    last_step = later.last_step;
    return *this;
  }
};

/// What the options integrate with, for plans, logs and summaries.
std::string heat_solver_name(const HeatSolverOptions& options);

/// True if the solver needs HeatSystem::symmetric_weights: CG, Cholesky and the
/// AMG cycle all work on the symmetric W (I - gamma J).
bool needs_symmetric_weights(const HeatSolverOptions& options);

/// The facts the automatic choice looks at.
struct HeatProblemFacts {
  long unknowns = 0;
  int dimension = 2;
  bool pattern_changes = false;  ///< moving particles: the neighbour pattern is rebuilt during the run
  bool symmetric = true;         ///< W L symmetric for some W > 0 (false with fixed-temperature particles)
};
/// Options with Auto replaced by a concrete solver (others unchanged), and why.
struct ResolvedHeatSolver {
  HeatSolverOptions options;
  std::string reason;
};
ResolvedHeatSolver resolve_heat_solver(const HeatSolverOptions& options, const HeatProblemFacts& facts);

class HeatIntegrator {
 public:
  virtual ~HeatIntegrator() = default;
  /// Advance the state from its current time to `t_out`; `temperature` holds the
  /// state in and out (size system.size()).
  virtual void advance_to(double t_out, double* temperature) = 0;
  /// Restart from (t, T): call when the system's sparsity pattern changed
  /// (neighbour list rebuilt) or the state was modified from outside. A direct
  /// solver redoes its symbolic analysis only if pattern_version() changed.
  virtual void restart(double t, const double* temperature) = 0;
  virtual HeatSolverStats stats() const = 0;
  virtual std::string name() const = 0;
};

/// Make the integrator the options ask for; `t0` and `temperature` are the initial state.
std::unique_ptr<HeatIntegrator> make_heat_integrator(HeatSystem& system, const HeatSolverOptions& options, double t0,
                                                     const double* temperature);

/// Forward Euler at dt = safety * 2 / (Gershgorin bound of L), re-evaluated each step.
class ExplicitHeatIntegrator final : public HeatIntegrator {
 public:
  ExplicitHeatIntegrator(HeatSystem& system, const HeatSolverOptions& options, double t0);
  void advance_to(double t_out, double* temperature) override;
  /// Counters restart with the state, as CVODE's do after CVodeReInit.
  void restart(double t, const double*) override {
    t_ = t;
    const long re = stats_.reinitialisations + 1;
    stats_ = HeatSolverStats{};
    stats_.reinitialisations = re;
  }
  HeatSolverStats stats() const override { return stats_; }
  std::string name() const override { return heat_solver_name(options_); }

 private:
  HeatSystem& system_;
  HeatSolverOptions options_;
  double t_;
  HeatSolverStats stats_;
};

}  // namespace thermosph
