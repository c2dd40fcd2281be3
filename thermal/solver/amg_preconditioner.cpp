#include "thermal/solver/amg_preconditioner.hpp"

#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <_hypre_parcsr_mv.h>
#include <mpi.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

namespace thermosph {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Every hypre call's error code, with the call's name and hypre's description.
void check(HYPRE_Int code, const char* call) {
  if (code == 0) return;
  char text[256] = {0};
  HYPRE_DescribeError(code, text);
  HYPRE_ClearAllErrors();
  throw std::runtime_error(std::string("hypre ") + call + " failed: " + text + " (" + std::to_string(code) + ")");
}

// hypre is built on MPI: initialise it once per process (a singleton run needs no
// launcher), and hypre after it; finalise both at exit, MPI only if we started it.
class HypreRuntime {
 public:
  static void ensure() { static HypreRuntime runtime; }

 private:
  bool started_mpi_ = false;
  HypreRuntime() {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) {
      // One process, no launcher: only the self transport, and the ob1 messaging
      // layer (probing UCX/OFI network stacks costs 0.2 s of start-up on these
      // machines). A user's own OMPI_MCA_* settings win (no overwrite).
      setenv("OMPI_MCA_btl", "self", 0);
      setenv("OMPI_MCA_pml", "ob1", 0);
      int provided = 0;
      if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
        throw std::runtime_error("MPI_Init_thread failed (hypre needs MPI, run here on one process)");
      started_mpi_ = true;
    }
    check(HYPRE_Init(), "HYPRE_Init");
  }
  ~HypreRuntime() {
    HYPRE_Finalize();
    int finalised = 0;
    MPI_Finalized(&finalised);
    if (started_mpi_ && !finalised) MPI_Finalize();
  }
};

struct MatrixDeleter {
  void operator()(hypre_IJMatrix_struct* m) const { HYPRE_IJMatrixDestroy(m); }
};
struct VectorDeleter {
  void operator()(hypre_IJVector_struct* v) const { HYPRE_IJVectorDestroy(v); }
};
struct SolverDeleter {
  void operator()(hypre_Solver_struct* s) const { HYPRE_BoomerAMGDestroy(s); }
};
using MatrixPtr = std::unique_ptr<hypre_IJMatrix_struct, MatrixDeleter>;
using VectorPtr = std::unique_ptr<hypre_IJVector_struct, VectorDeleter>;
using SolverPtr = std::unique_ptr<hypre_Solver_struct, SolverDeleter>;

VectorPtr make_vector(HYPRE_BigInt n) {
  HYPRE_IJVector v = nullptr;
  check(HYPRE_IJVectorCreate(MPI_COMM_SELF, 0, n - 1, &v), "HYPRE_IJVectorCreate");
  VectorPtr owned(v);
  check(HYPRE_IJVectorSetObjectType(v, HYPRE_PARCSR), "HYPRE_IJVectorSetObjectType");
  check(HYPRE_IJVectorInitialize(v), "HYPRE_IJVectorInitialize");
  check(HYPRE_IJVectorAssemble(v), "HYPRE_IJVectorAssemble");
  return owned;
}

HYPRE_ParVector par_vector(const VectorPtr& v) {
  void* object = nullptr;
  check(HYPRE_IJVectorGetObject(v.get(), &object), "HYPRE_IJVectorGetObject");
  return static_cast<HYPRE_ParVector>(object);
}

double* local_data(HYPRE_ParVector v) { return hypre_VectorData(hypre_ParVectorLocalVector(v)); }

}  // namespace

struct AmgPreconditioner::Impl {
  int dimension;
  int aggressive_levels = 0;
  HYPRE_BigInt n = 0;
  MatrixPtr matrix;
  VectorPtr rhs, solution;
  SolverPtr amg;
  // CSR of B (= CSC of J read column by column, B symmetric), reused between setups.
  std::vector<HYPRE_Int> row_sizes;
  std::vector<HYPRE_BigInt> rows, cols;
  std::vector<double> values;
};

AmgPreconditioner::AmgPreconditioner(int dimension, int aggressive_levels) : impl_(std::make_unique<Impl>()) {
  HypreRuntime::ensure();
  impl_->dimension = dimension;
  impl_->aggressive_levels = aggressive_levels;
}

AmgPreconditioner::~AmgPreconditioner() = default;

void AmgPreconditioner::setup(const SparseMatrixCsc& jacobian, const std::vector<double>& weights, double gamma) {
  const auto start = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  const auto n = static_cast<HYPRE_BigInt>(jacobian.rows());
  if (jacobian.rows() > std::numeric_limits<HYPRE_Int>::max() ||
      jacobian.nonZeros() > std::numeric_limits<HYPRE_Int>::max())
    throw std::runtime_error("AMG: " + std::to_string(jacobian.nonZeros()) +
                             " non-zeros exceed hypre's 32-bit index range");
  if (static_cast<HYPRE_BigInt>(weights.size()) != n)
    throw std::logic_error("AMG: " + std::to_string(weights.size()) + " weights for " + std::to_string(n) +
                           " unknowns");
  // Row j of B = column j of B (symmetric): B_ij = w_i (delta_ij - gamma J_ij).
  m.row_sizes.assign(n, 0);
  m.rows.resize(n);
  m.cols.resize(jacobian.nonZeros());
  m.values.resize(jacobian.nonZeros());
  std::size_t e = 0;
  for (HYPRE_BigInt j = 0; j < n; ++j) {
    m.rows[j] = j;
    for (SparseMatrixCsc::InnerIterator it(jacobian, j); it; ++it, ++e) {
      const auto i = static_cast<HYPRE_BigInt>(it.row());
      m.cols[e] = i;
      m.values[e] = weights[i] * ((i == j ? 1.0 : 0.0) - gamma * it.value());
    }
    m.row_sizes[j] = static_cast<HYPRE_Int>(jacobian.outerIndexPtr()[j + 1] - jacobian.outerIndexPtr()[j]);
  }
  HYPRE_IJMatrix a = nullptr;
  check(HYPRE_IJMatrixCreate(MPI_COMM_SELF, 0, n - 1, 0, n - 1, &a), "HYPRE_IJMatrixCreate");
  MatrixPtr matrix(a);
  check(HYPRE_IJMatrixSetObjectType(a, HYPRE_PARCSR), "HYPRE_IJMatrixSetObjectType");
  check(HYPRE_IJMatrixSetRowSizes(a, m.row_sizes.data()), "HYPRE_IJMatrixSetRowSizes");
  check(HYPRE_IJMatrixInitialize(a), "HYPRE_IJMatrixInitialize");
  check(HYPRE_IJMatrixSetValues(a, static_cast<HYPRE_Int>(n), m.row_sizes.data(), m.rows.data(), m.cols.data(),
                                m.values.data()),
        "HYPRE_IJMatrixSetValues");
  check(HYPRE_IJMatrixAssemble(a), "HYPRE_IJMatrixAssemble");
  void* object = nullptr;
  check(HYPRE_IJMatrixGetObject(a, &object), "HYPRE_IJMatrixGetObject");
  auto parcsr = static_cast<HYPRE_ParCSRMatrix>(object);

  if (m.n != n) {
    m.rhs = make_vector(n);
    m.solution = make_vector(n);
    m.n = n;
  }
  HYPRE_Solver solver = nullptr;
  check(HYPRE_BoomerAMGCreate(&solver), "HYPRE_BoomerAMGCreate");
  SolverPtr amg(solver);
  // A preconditioner: one V-cycle from a zero guess, no convergence test.
  check(HYPRE_BoomerAMGSetMaxIter(solver, 1), "HYPRE_BoomerAMGSetMaxIter");
  check(HYPRE_BoomerAMGSetTol(solver, 0.0), "HYPRE_BoomerAMGSetTol");
  check(HYPRE_BoomerAMGSetPrintLevel(solver, 0), "HYPRE_BoomerAMGSetPrintLevel");
  check(HYPRE_BoomerAMGSetCoarsenType(solver, 10), "HYPRE_BoomerAMGSetCoarsenType");  // HMIS
  check(HYPRE_BoomerAMGSetInterpType(solver, 6), "HYPRE_BoomerAMGSetInterpType");     // extended+i
  check(HYPRE_BoomerAMGSetPMaxElmts(solver, 4), "HYPRE_BoomerAMGSetPMaxElmts");
  check(HYPRE_BoomerAMGSetAggNumLevels(solver, m.aggressive_levels), "HYPRE_BoomerAMGSetAggNumLevels");
  check(HYPRE_BoomerAMGSetStrongThreshold(solver, m.dimension == 3 ? 0.5 : 0.25), "HYPRE_BoomerAMGSetStrongThreshold");
  // Symmetric V-cycle: l1 Gauss-Seidel forward on the way down, backward on the way
  // up, in lexicographic order; Gaussian elimination on the coarsest level.
  check(HYPRE_BoomerAMGSetCycleRelaxType(solver, 13, 1), "HYPRE_BoomerAMGSetCycleRelaxType");
  check(HYPRE_BoomerAMGSetCycleRelaxType(solver, 14, 2), "HYPRE_BoomerAMGSetCycleRelaxType");
  check(HYPRE_BoomerAMGSetCycleRelaxType(solver, 9, 3), "HYPRE_BoomerAMGSetCycleRelaxType");
  check(HYPRE_BoomerAMGSetRelaxOrder(solver, 0), "HYPRE_BoomerAMGSetRelaxOrder");
  check(HYPRE_BoomerAMGSetup(solver, parcsr, par_vector(m.rhs), par_vector(m.solution)), "HYPRE_BoomerAMGSetup");
  // The old hierarchy goes only once the new one stands (the solver refers to the matrix).
  m.amg = std::move(amg);
  m.matrix = std::move(matrix);
  gamma_ = gamma;
  ready_ = true;
  ++stats_.setups;
  stats_.setup_seconds += seconds_since(start);
}

void AmgPreconditioner::apply(const double* r, double* z, const double* in_scale, const double* out_scale) {
  if (!ready_) throw std::logic_error("AmgPreconditioner::apply before setup");
  const auto start = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  HYPRE_ParVector b = par_vector(m.rhs), x = par_vector(m.solution);
  double* bb = local_data(b);
  double* xx = local_data(x);
  for (HYPRE_BigInt j = 0; j < m.n; ++j) {
    bb[j] = in_scale[j] * r[j];
    xx[j] = 0.0;
  }
  void* object = nullptr;
  check(HYPRE_IJMatrixGetObject(m.matrix.get(), &object), "HYPRE_IJMatrixGetObject");
  check(HYPRE_BoomerAMGSolve(m.amg.get(), static_cast<HYPRE_ParCSRMatrix>(object), b, x), "HYPRE_BoomerAMGSolve");
  for (HYPRE_BigInt j = 0; j < m.n; ++j) z[j] = out_scale ? out_scale[j] * xx[j] : xx[j];
  ++stats_.applications;
  stats_.apply_seconds += seconds_since(start);
}

}  // namespace thermosph
