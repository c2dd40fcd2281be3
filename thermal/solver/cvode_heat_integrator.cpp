#include "thermal/solver/cvode_heat_integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunlinsol/sunlinsol_pcg.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>

#include "sph/errors.hpp"
#include "thermal/solver/amg_preconditioner.hpp"
#include "thermal/solver/cholmod_newton_solver.hpp"
#include "thermal/solver/heat_vector.hpp"

namespace thermosph {

namespace {

static_assert(sizeof(sunindextype) == sizeof(std::int64_t), "SUNDIALS must use 64-bit indices like SparseMatrixCsc");

// Unknowns from which the Krylov products run on OpenMP threads.
constexpr sunindextype kThreadedVectorSize = kThreadedHeatRows;

// One checker for every SUNDIALS call: throws with the call's name and the flag name.
void check(int flag, const char* call) {
  if (flag >= 0) return;
  char* name = CVodeGetReturnFlagName(flag);
  std::string text = std::string(call) + " failed: " + (name ? name : "?") + " (" + std::to_string(flag) + ")";
  std::free(name);
  throw std::runtime_error(text);
}
template <class T>
T* check_ptr(T* p, const char* call) {
  if (!p) throw std::runtime_error(std::string(call) + " returned NULL");
  return p;
}

struct ContextDeleter {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct SolverDeleter {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct CvodeDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};

using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using SolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SolverDeleter>;
using CvodePtr = std::unique_ptr<void, CvodeDeleter>;

}  // namespace

struct CvodeHeatIntegrator::Impl {
  HeatSystem& system;
  HeatSolverOptions options;
  // Declaration order = construction order; destruction runs in reverse, so the
  // context (first) is destroyed last.
  ContextPtr context;
  VectorPtr state;
  MatrixPtr jacobian;
  SolverPtr linear_solver;                       ///< KLU, SPGMR, PCG
  std::unique_ptr<CholmodNewtonSolver> cholmod;  ///< owns its SUNDIALS handle; outlives cvode
  std::unique_ptr<AmgPreconditioner> amg;
  CvodePtr cvode;
  std::exception_ptr callback_error;
  double t = 0.0;
  long reinitialisations = 0;
  long symbolic_analyses = 0;
  std::uint64_t analysed_version = 0;  ///< pattern version of the direct solver's symbolic factorisation
  // PCG on the symmetrised state u = W^{1/2} T (see HeatSystem::symmetric_weights):
  // scale = sqrt(w) per unknown, empty when the state is T itself.
  std::vector<double> scale, scratch_t;
  VectorPtr absolute_tolerance;
  // W = diag(m c) for CHOLMOD's B = W (I - gamma J) and AMG's hierarchy of it.
  std::vector<double> weights;

  bool symmetrised() const { return !scale.empty(); }
  bool direct() const {
    return options.kind == HeatSolverKind::CvodeKlu || options.kind == HeatSolverKind::CvodeCholmod;
  }
  bool needs_weights() const { return needs_symmetric_weights(options); }
  // T -> state, state -> T.
  void to_state(const double* t, double* u) const {
    const std::size_t n = scratch_t.size();
    for (std::size_t j = 0; j < n; ++j) u[j] = symmetrised() ? scale[j] * t[j] : t[j];
  }
  void from_state(const double* u, double* t) const {
    const std::size_t n = scratch_t.size();
    for (std::size_t j = 0; j < n; ++j) t[j] = symmetrised() ? u[j] / scale[j] : u[j];
  }
  // The temperatures of a state vector (a view of it when not symmetrised).
  const double* temperatures(N_Vector y) {
    if (!symmetrised()) return N_VGetArrayPointer(y);
    from_state(N_VGetArrayPointer(y), scratch_t.data());
    return scratch_t.data();
  }
  // Fetch the weights W (CHOLMOD, AMG, PCG); PCG also integrates u = sqrt(w) T and
  // scales the absolute tolerance alike.
  void load_weights(void* cv) {
    if (!needs_weights()) return;
    std::vector<double>& w = weights;
    if (!system.symmetric_weights(w))
      throw std::runtime_error(heat_solver_name(options) +
                               " needs a heat system with symmetrising weights W (W J symmetric); this one has none "
                               "(fixed-temperature particles?): use cvode_spgmr with Jacobi, or cvode_klu");
    for (std::size_t j = 0; j < w.size(); ++j)
      if (!(w[j] > 0.0))
        throw std::runtime_error("CVODE: non-positive symmetrising weight m c at unknown " + std::to_string(j));
    if (options.kind != HeatSolverKind::CvodePcg) return;
    scale.resize(w.size());
    for (std::size_t j = 0; j < w.size(); ++j) scale[j] = std::sqrt(w[j]);
    jtimes_values_version = symmetrised_version = 0;  // the symmetrised matrix used the old scale
    double* a = N_VGetArrayPointer(absolute_tolerance.get());
    for (std::size_t j = 0; j < w.size(); ++j) a[j] = options.absolute_tolerance * scale[j];
    check(CVodeSVtolerances(cv, options.relative_tolerance, absolute_tolerance.get()), "CVodeSVtolerances");
  }

  Impl(HeatSystem& s, const HeatSolverOptions& o) : system(s), options(o) {}

  // Copy the CSC matrix (pattern and values) into the SUNDIALS sparse matrix,
  // reallocating if the number of non-zeros changed.
  void copy_matrix(const SparseMatrixCsc& l, SUNMatrix target) {
    const sunindextype nnz = l.nonZeros();
    if (SUNSparseMatrix_NNZ(target) < nnz) check(SUNSparseMatrix_Reallocate(target, nnz), "SUNSparseMatrix_Reallocate");
    std::copy(l.outerIndexPtr(), l.outerIndexPtr() + l.outerSize() + 1, SUNSparseMatrix_IndexPointers(target));
    std::copy(l.innerIndexPtr(), l.innerIndexPtr() + nnz, SUNSparseMatrix_IndexValues(target));
    std::copy(l.valuePtr(), l.valuePtr() + nnz, SUNSparseMatrix_Data(target));
  }

  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      double* out = N_VGetArrayPointer(ydot);
      self->system.rhs(t, self->temperatures(y), out);
      if (self->symmetrised())  // u' = W^{1/2} T'
        for (std::size_t j = 0; j < self->scale.size(); ++j) out[j] *= self->scale[j];
      return 0;
    } catch (...) {
      self->callback_error = std::current_exception();
      return -1;  // unrecoverable: CVode returns, the error is rethrown there
    }
  }

  static int jac(realtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    try {
      const SparseMatrixCsc& l = self->system.jacobian(t, N_VGetArrayPointer(y));
      // KLU refactors numerically on the pattern it analysed: a changed pattern
      // without restart() would silently reuse a stale symbolic factorisation.
      if (self->system.pattern_version() != self->analysed_version)
        throw std::logic_error("CVODE (direct solver): the Jacobian's sparsity pattern changed (version " +
                               std::to_string(self->system.pattern_version()) + ", analysed " +
                               std::to_string(self->analysed_version) + ") without a restart of the integrator");
      self->copy_matrix(l, J);
      return 0;
    } catch (...) {
      self->callback_error = std::current_exception();
      return -1;
    }
  }

  // J v for the Krylov solvers: the conduction matrix applied to v.
  static int jtimes(N_Vector v, N_Vector jv, realtype t, N_Vector y, N_Vector, void* user, N_Vector) {
    auto* self = static_cast<Impl*>(user);
    try {
      const SparseMatrixCsc& l = self->system.jacobian(t, self->temperatures(y));
      const auto n = static_cast<Eigen::Index>(l.rows());
      Eigen::Map<Eigen::VectorXd> out(N_VGetArrayPointer(jv), n);
      if (!self->symmetrised()) {
        Eigen::Map<const Eigen::VectorXd> vv(N_VGetArrayPointer(v), n);
        out.noalias() = l * vv;
        return 0;
      }
      // (S J S^{-1}) v with S = W^{1/2}: symmetric, so PCG applies for any mix of
      // materials. W J symmetric gives (S J S^{-1})_ij = (s_j / s_i) J_ji, so row i of
      // the product is a gather over column i of the CSC matrix: no scatter, and the
      // columns split over threads without write conflicts.
      const double* vin = N_VGetArrayPointer(v);
      const double* s = self->scale.data();
      double* o = out.data();
      // The same Jacobian values as the last product: multiply by the symmetrised
      // matrix itself, kept with 32-bit indices and single-precision couplings (8
      // bytes a non-zero read instead of 16, one gather instead of two; the sums stay
      // double) and a double diagonal compensated for the couplings' rounding, so
      // that S_f s = S s for s = W^{1/2} 1, the direction conservation makes (nearly)
      // null: the rounding moves each coupling by at most 6e-8 of itself and leaves
      // the smooth modes alone, however stiff gamma |J|. A Jacobian that changes at
      // every call (temperature-dependent conduction), or one beyond 32-bit indices,
      // keeps the direct gather.
      const std::uint64_t values = self->system.values_version();
      if (values != 0 && values == self->jtimes_values_version && l.nonZeros() <= std::numeric_limits<int>::max()) {
        if (self->symmetrised_version != values) self->build_symmetrised(l);
        const int* start = self->symmetrised_start.data();
        const int* column = self->symmetrised_column.data();
        const float* value = self->symmetrised_value.data();
        const double* diagonal = self->symmetrised_diagonal.data();
#pragma omp parallel for schedule(static) if (n >= kThreadedVectorSize)
        for (Eigen::Index i = 0; i < n; ++i) {
          double acc = diagonal[i] * vin[i];
          for (int k = start[i]; k < start[i + 1]; ++k) acc += value[k] * vin[column[k]];
          o[i] = acc;
        }
        return 0;
      }
      self->jtimes_values_version = values;
      const std::int64_t* start = l.outerIndexPtr();
      const std::int64_t* rows = l.innerIndexPtr();
      const double* v_l = l.valuePtr();
#pragma omp parallel for schedule(static) if (n >= kThreadedVectorSize)
      for (Eigen::Index i = 0; i < n; ++i) {
        double acc = 0.0;
        for (std::int64_t k = start[i]; k < start[i + 1]; ++k) acc += v_l[k] * s[rows[k]] * vin[rows[k]];
        o[i] = acc / s[i];
      }
      return 0;
    } catch (...) {
      self->callback_error = std::current_exception();
      return -1;
    }
  }

  // S J S^{-1} in CSR with 32-bit indices, row i = column i of J scaled by s_j / s_i
  // (see jtimes), for the values version symmetrised_version: couplings in float
  // (the diagonal's slot 0), the diagonal in double with
  //   d_i = S_ii + sum_{k != i} (S_ik - fl(S_ik)) s_k / s_i.
  std::uint64_t jtimes_values_version = 0, symmetrised_version = 0;
  std::vector<int> symmetrised_start, symmetrised_column;
  std::vector<float> symmetrised_value;
  std::vector<double> symmetrised_diagonal;
  void build_symmetrised(const SparseMatrixCsc& l) {
    const auto n = static_cast<Eigen::Index>(l.rows());
    const std::int64_t* start = l.outerIndexPtr();
    const std::int64_t* rows = l.innerIndexPtr();
    const double* values = l.valuePtr();
    const double* s = scale.data();
    symmetrised_start.resize(n + 1);
    symmetrised_column.resize(l.nonZeros());
    symmetrised_value.resize(l.nonZeros());
    symmetrised_diagonal.assign(n, 0.0);
    for (Eigen::Index i = 0; i <= n; ++i) symmetrised_start[i] = static_cast<int>(start[i]);
#pragma omp parallel for schedule(static) if (n >= kThreadedVectorSize)
    for (Eigen::Index i = 0; i < n; ++i) {
      double diagonal = 0.0;
      for (std::int64_t k = start[i]; k < start[i + 1]; ++k) {
        const auto j = static_cast<Eigen::Index>(rows[k]);
        const double exact = values[k] * s[j] / s[i];
        symmetrised_column[k] = static_cast<int>(j);
        if (j == i) {
          symmetrised_value[k] = 0.0f;
          diagonal += exact;
        } else {
          symmetrised_value[k] = static_cast<float>(exact);
          diagonal += (exact - static_cast<double>(symmetrised_value[k])) * s[j] / s[i];
        }
      }
      symmetrised_diagonal[i] = diagonal;
    }
    symmetrised_version = system.values_version();
  }

  // Preconditioners of the Krylov solvers. Jacobi: P = diag(I - gamma J), setup
  // stores the diagonal of J, solve divides by 1 - gamma J_jj (the diagonal of
  // W^{1/2} J W^{-1/2} is the diagonal of J). Cheap and linear in the particles,
  // but its iteration count grows with the resolution. AMG: one V-cycle (BoomerAMG hierarchy)
  // on W (I - gamma J), rebuilt when the Jacobian is stale or gamma moved by more
  // than options.amg_gamma_tolerance since the build.
  std::vector<double> jacobian_diagonal;
  double jacobian_diagonal_max = 0.0;    ///< max_j |J_jj|
  std::uint64_t amg_values_version = 0;  ///< values version the AMG hierarchy was built on
  bool amg_active = false;               ///< this setup preconditions with AMG (else Jacobi)
  static int precondition_setup(realtype t, N_Vector y, N_Vector, booleantype jok, booleantype* jcur, realtype gamma,
                                void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      *jcur = SUNFALSE;
      if (!jok || self->jacobian_diagonal.empty()) {
        const SparseMatrixCsc& l = self->system.jacobian(t, self->temperatures(y));
        self->jacobian_diagonal.assign(l.rows(), 0.0);
        self->jacobian_diagonal_max = 0.0;
        for (int j = 0; j < l.outerSize(); ++j)
          for (SparseMatrixCsc::InnerIterator it(l, j); it; ++it)
            if (it.row() == j) {
              self->jacobian_diagonal[j] = it.value();
              self->jacobian_diagonal_max = std::max(self->jacobian_diagonal_max, std::abs(it.value()));
            }
        *jcur = SUNTRUE;
      }
      if (!self->amg) return 0;
      // While gamma |J_jj| is small, I - gamma J is close to its diagonal and Jacobi
      // needs a few iterations: cheaper than building a hierarchy (CVODE's first,
      // small steps, when gamma also changes fastest).
      self->amg_active = gamma * self->jacobian_diagonal_max >= self->options.amg_min_stiffness;
      if (!self->amg_active) return 0;
      // The interpolations are built for a stiffer Newton matrix, B(F gamma) with
      // F = amg_build_factor, and serve while gamma stays within amg_gamma_tolerance
      // (relative) of that build's F gamma, which covers every smaller gamma; each new
      // gamma gets the exact coarse operators (retarget), so the cycle always matches
      // the current Newton matrix. Measured on heat_plate: 100k, rtol 4e-8, F = 1 rebuilt
      // 4 times (750 PCG iterations), F = 10 twice (745), F = 100 once (745); 1M, rtol
      // 1e-6, F = 1 5 builds, max error 3.7e-5 K; F = 10 2 builds, 4.0e-5 K; F = 100
      // 2 builds, 6.2e-4 K (the same steps and iterations, a less accurate solution).
      const bool close =
          self->amg->ready() && std::abs(gamma / self->amg->built_gamma() - 1.0) <= self->options.amg_gamma_tolerance;
      // CVODE calls the Jacobian stale by age (every 51 steps); for a linear
      // problem it never is: the values version says whether it changed.
      const std::uint64_t values = self->system.values_version();
      const bool current = jok || (values != 0 && values == self->amg_values_version);
      if (!current || !close) {
        const SparseMatrixCsc& l = self->system.jacobian(t, self->temperatures(y));
        self->amg->setup(l, self->weights, gamma * self->options.amg_build_factor);
        if (self->options.amg_build_factor != 1.0) self->amg->retarget(l, self->weights, gamma);
        self->amg_values_version = self->system.values_version();
      } else if (gamma != self->amg->gamma()) {
        self->amg->retarget(self->system.jacobian(t, self->temperatures(y)), self->weights, gamma);
      }
      return 0;
    } catch (...) {
      self->callback_error = std::current_exception();
      return -1;
    }
  }
  static int precondition_solve(realtype, N_Vector, N_Vector, N_Vector r, N_Vector z, realtype gamma, realtype, int,
                                void* user) {
    auto* self = static_cast<Impl*>(user);
    try {
      const double* rr = N_VGetArrayPointer(r);
      double* zz = N_VGetArrayPointer(z);
      if (self->amg && self->amg_active) {
        if (self->symmetrised())
          self->amg->apply(rr, zz, self->scale.data(), self->scale.data());
        else
          self->amg->apply(rr, zz, self->weights.data(), nullptr);
        return 0;
      }
      const std::size_t n = self->jacobian_diagonal.size();
      for (std::size_t j = 0; j < n; ++j) zz[j] = rr[j] / (1.0 - gamma * self->jacobian_diagonal[j]);
      return 0;
    } catch (...) {
      self->callback_error = std::current_exception();
      return -1;
    }
  }

  void rethrow_callback_error() {
    if (cholmod) cholmod->rethrow_error();
    if (callback_error) {
      auto e = callback_error;
      callback_error = nullptr;
      std::rethrow_exception(e);
    }
  }
};

CvodeHeatIntegrator::CvodeHeatIntegrator(HeatSystem& system, const HeatSolverOptions& options, double t0,
                                         const double* temperature)
    : impl_(std::make_unique<Impl>(system, options)) {
  Impl& m = *impl_;
  const sunindextype n = system.size();
  SUNContext ctx = nullptr;
  check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
  m.context.reset(ctx);
  // CVODE's vectors: our own N_Vector (heat_vector.hpp: Debian's serial and OpenMP
  // vector modules are built without optimisation), threaded from kThreadedHeatRows
  // unknowns. KLU accepts only SUNDIALS' serial-type vectors, so it keeps those.
  if (options.kind == HeatSolverKind::CvodeKlu) {
    m.state.reset(check_ptr(N_VNew_Serial(n, ctx), "N_VNew_Serial"));
    m.absolute_tolerance.reset(check_ptr(N_VNew_Serial(n, ctx), "N_VNew_Serial"));
  } else {
    m.state.reset(make_heat_vector(n, ctx));
    m.absolute_tolerance.reset(make_heat_vector(n, ctx));
  }
  m.scratch_t.resize(n);
  m.cvode.reset(check_ptr(CVodeCreate(CV_BDF, ctx), "CVodeCreate"));
  void* cv = m.cvode.get();
  std::copy(temperature, temperature + n, N_VGetArrayPointer(m.state.get()));
  check(CVodeInit(cv, Impl::rhs, t0, m.state.get()), "CVodeInit");
  check(CVodeSetUserData(cv, &m), "CVodeSetUserData");
  // CVODE's own error prints are replaced by one message in the scene's terms.
  check(CVodeSetErrFile(cv, nullptr), "CVodeSetErrFile");
  check(CVodeSStolerances(cv, options.relative_tolerance, options.absolute_tolerance), "CVodeSStolerances");
  m.load_weights(cv);
  if (m.symmetrised()) {  // start from u = W^{1/2} T
    m.to_state(temperature, N_VGetArrayPointer(m.state.get()));
    check(CVodeReInit(cv, t0, m.state.get()), "CVodeReInit");
  }
  check(CVodeSetMaxOrd(cv, options.max_order), "CVodeSetMaxOrd");
  check(CVodeSetMaxNumSteps(cv, options.max_steps), "CVodeSetMaxNumSteps");
  check(CVodeSetLSetupFrequency(cv, options.setup_frequency), "CVodeSetLSetupFrequency");
  check(CVodeSetDeltaGammaMaxLSetup(cv, options.delta_gamma_max), "CVodeSetDeltaGammaMaxLSetup");
  if (options.kind == HeatSolverKind::Auto)
    throw std::logic_error("CvodeHeatIntegrator: resolve thermal.solver = \"auto\" first (resolve_heat_solver)");
  if (m.direct()) {
    const SparseMatrixCsc& l = system.jacobian(t0, temperature);
    m.jacobian.reset(
        check_ptr(SUNSparseMatrix(n, n, std::max<sunindextype>(1, l.nonZeros()), CSC_MAT, ctx), "SUNSparseMatrix"));
    m.copy_matrix(l, m.jacobian.get());
    m.analysed_version = system.pattern_version();
    if (options.kind == HeatSolverKind::CvodeKlu) {
      m.symbolic_analyses = 1;
      m.linear_solver.reset(check_ptr(SUNLinSol_KLU(m.state.get(), m.jacobian.get(), ctx), "SUNLinSol_KLU"));
      check(SUNLinSol_KLUSetOrdering(m.linear_solver.get(), options.klu_ordering), "SUNLinSol_KLUSetOrdering");
      check(CVodeSetLinearSolver(cv, m.linear_solver.get(), m.jacobian.get()), "CVodeSetLinearSolver");
    } else {
      m.cholmod = std::make_unique<CholmodNewtonSolver>(ctx, system, m.weights);
      check(CVodeSetLinearSolver(cv, m.cholmod->get(), m.jacobian.get()), "CVodeSetLinearSolver");
    }
    check(CVodeSetJacFn(cv, Impl::jac), "CVodeSetJacFn");
  } else {
    const int maxl = options.krylov_dimension;
    const bool preconditioned = options.preconditioner != HeatPreconditioner::None;
    const int prec = preconditioned ? SUN_PREC_LEFT : SUN_PREC_NONE;
    if (options.preconditioner == HeatPreconditioner::Amg)
      m.amg = std::make_unique<AmgPreconditioner>(system.dimension(), options.amg_aggressive_levels);
    if (options.kind == HeatSolverKind::CvodeSpgmr)
      m.linear_solver.reset(check_ptr(SUNLinSol_SPGMR(m.state.get(), prec, maxl, ctx), "SUNLinSol_SPGMR"));
    else
      m.linear_solver.reset(check_ptr(SUNLinSol_PCG(m.state.get(), prec, maxl, ctx), "SUNLinSol_PCG"));
    check(CVodeSetLinearSolver(cv, m.linear_solver.get(), nullptr), "CVodeSetLinearSolver");
    check(CVodeSetJacTimes(cv, nullptr, Impl::jtimes), "CVodeSetJacTimes");
    if (preconditioned)
      check(CVodeSetPreconditioner(cv, Impl::precondition_setup, Impl::precondition_solve), "CVodeSetPreconditioner");
  }
  m.t = t0;
}

CvodeHeatIntegrator::~CvodeHeatIntegrator() = default;
CvodeHeatIntegrator::CvodeHeatIntegrator(CvodeHeatIntegrator&&) noexcept = default;
CvodeHeatIntegrator& CvodeHeatIntegrator::operator=(CvodeHeatIntegrator&&) noexcept = default;

void CvodeHeatIntegrator::advance_to(double t_out, double* temperature) {
  Impl& m = *impl_;
  if (t_out <= m.t) return;
  if (m.direct() && m.system.pattern_version() != m.analysed_version)
    throw std::logic_error("CvodeHeatIntegrator::advance_to: the system's sparsity pattern changed (version " +
                           std::to_string(m.system.pattern_version()) + ", direct solver analysed " +
                           std::to_string(m.analysed_version) + "): call restart() first");
  realtype t_reached = m.t;
  const int flag = CVode(m.cvode.get(), t_out, m.state.get(), &t_reached, CV_NORMAL);
  m.rethrow_callback_error();
  if (flag < 0) {
    // The solver gave up: say what it means in the scene's terms.
    char* name = CVodeGetReturnFlagName(flag);
    std::string what = std::string("CVODE stopped at t = ") + std::to_string(t_reached) + " s on its way to " +
                       std::to_string(t_out) + " s (" + (name ? name : "?") + "): ";
    std::free(name);
    switch (flag) {
      case CV_TOO_MUCH_WORK:
        what += "more than thermal.max_steps = " + std::to_string(m.options.max_steps) + " internal steps";
        break;
      case CV_TOO_MUCH_ACC:
        what += "the tolerances asked for are below machine precision (raise thermal.relative_tolerance)";
        break;
      case CV_ERR_FAILURE:
        what += "repeated error-test failures (a discontinuous source or state?)";
        break;
      case CV_CONV_FAILURE:
        what += "repeated Newton convergence failures (try thermal.solver = \"cvode_cholmod\")";
        break;
      default:
        what += "see the SUNDIALS CVODE documentation of this flag";
    }
    throw SolverError(what);
  }
  m.t = t_reached;
  m.from_state(N_VGetArrayPointer(m.state.get()), temperature);
}

void CvodeHeatIntegrator::restart(double t, const double* temperature) {
  Impl& m = *impl_;
  const int n = m.system.size();
  if (N_VGetLength(m.state.get()) != n)
    throw std::logic_error("CvodeHeatIntegrator::restart: the number of unknowns changed; make a new integrator");
  m.load_weights(m.cvode.get());  // c(T) may have changed: new weights, new tolerances
  m.to_state(temperature, N_VGetArrayPointer(m.state.get()));
  if (m.options.kind == HeatSolverKind::CvodeKlu && m.system.pattern_version() != m.analysed_version) {
    // New sparsity pattern: copy it and redo KLU's symbolic analysis. With the
    // same pattern only the values change, and the next setup refactors them.
    const SparseMatrixCsc& l = m.system.jacobian(t, temperature);
    m.copy_matrix(l, m.jacobian.get());
    check(SUNLinSol_KLUReInit(m.linear_solver.get(), m.jacobian.get(), l.nonZeros(), SUNKLU_REINIT_FULL),
          "SUNLinSol_KLUReInit");
    m.analysed_version = m.system.pattern_version();
    ++m.symbolic_analyses;
  }
  // CHOLMOD compares the pattern version at its next setup and analyses again itself.
  if (m.options.kind == HeatSolverKind::CvodeCholmod) m.analysed_version = m.system.pattern_version();
  m.jacobian_diagonal.clear();  // Jacobi preconditioner: refresh at the next setup
  if (m.amg) {                  // AMG: rebuild at the next setup (new matrix)
    m.amg->invalidate();
    m.amg->reset_stats();
  }
  if (m.cholmod) m.cholmod->reset_stats();
  check(CVodeReInit(m.cvode.get(), t, m.state.get()), "CVodeReInit");
  m.t = t;
  ++m.reinitialisations;
}

HeatSolverStats CvodeHeatIntegrator::stats() const {
  void* cv = impl_->cvode.get();
  HeatSolverStats s;
  check(CVodeGetNumSteps(cv, &s.steps), "CVodeGetNumSteps");
  check(CVodeGetNumRhsEvals(cv, &s.rhs_evaluations), "CVodeGetNumRhsEvals");
  check(CVodeGetNumLinSolvSetups(cv, &s.linear_setups), "CVodeGetNumLinSolvSetups");
  check(CVodeGetNumErrTestFails(cv, &s.error_test_failures), "CVodeGetNumErrTestFails");
  check(CVodeGetNumNonlinSolvIters(cv, &s.nonlinear_iterations), "CVodeGetNumNonlinSolvIters");
  check(CVodeGetNumNonlinSolvConvFails(cv, &s.nonlinear_convergence_failures), "CVodeGetNumNonlinSolvConvFails");
  check(CVodeGetNumJacEvals(cv, &s.jacobian_evaluations), "CVodeGetNumJacEvals");
  check(CVodeGetNumLinIters(cv, &s.linear_iterations), "CVodeGetNumLinIters");
  check(CVodeGetNumLinConvFails(cv, &s.linear_convergence_failures), "CVodeGetNumLinConvFails");
  realtype h = 0.0;
  check(CVodeGetLastStep(cv, &h), "CVodeGetLastStep");
  s.last_step = h;
  s.reinitialisations = impl_->reinitialisations;
  s.symbolic_analyses = impl_->symbolic_analyses;
  if (impl_->cholmod) {
    const CholmodStats& c = impl_->cholmod->stats();
    s.symbolic_analyses = c.analyses;
    s.factorisations = c.factorisations;
    s.factorisation_seconds = c.analyse_seconds + c.factorise_seconds;
  }
  if (impl_->amg) {
    s.factorisations = impl_->amg->stats().setups;
    s.factorisation_seconds = impl_->amg->stats().setup_seconds;
    s.retargets = impl_->amg->stats().retargets;
    s.retarget_seconds = impl_->amg->stats().retarget_seconds;
    s.preconditioner_solves = impl_->amg->stats().applications;
    s.preconditioner_seconds = impl_->amg->stats().apply_seconds;
  }
  return s;
}

std::string CvodeHeatIntegrator::name() const { return heat_solver_name(impl_->options); }

std::unique_ptr<HeatIntegrator> make_heat_integrator(HeatSystem& system, const HeatSolverOptions& options, double t0,
                                                     const double* temperature) {
  if (options.kind == HeatSolverKind::Explicit) return std::make_unique<ExplicitHeatIntegrator>(system, options, t0);
  return std::make_unique<CvodeHeatIntegrator>(system, options, t0, temperature);
}

}  // namespace thermosph
