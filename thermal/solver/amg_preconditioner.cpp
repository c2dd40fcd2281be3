#include "thermal/solver/amg_preconditioner.hpp"

#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <_hypre_parcsr_ls.h>
#include <_hypre_parcsr_mv.h>
#include <mpi.h>
#include <omp.h>

#include <Eigen/Sparse>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

#include "thermal/solver/amg_cycle.hpp"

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

// The fine operator as a hypre matrix that borrows our arrays: column indices and
// values stay ours (data owner 0), the row starts and the empty off-process block are
// hypre's (it frees them). No IJ assembly: that copied and sorted 21M entries per
// build at 1M unknowns.
struct ParCsrDeleter {
  void operator()(hypre_ParCSRMatrix* m) const { hypre_ParCSRMatrixDestroy(m); }
};
using ParCsrPtr = std::unique_ptr<hypre_ParCSRMatrix, ParCsrDeleter>;

ParCsrPtr borrow_as_parcsr(CsrMatrix& a) {
  HYPRE_BigInt starts[2] = {0, a.rows};
  ParCsrPtr m(hypre_ParCSRMatrixCreate(MPI_COMM_SELF, a.rows, a.cols, starts, starts, 0,
                                       static_cast<HYPRE_Int>(a.value.size()), 0));
  if (!m) throw std::runtime_error("hypre_ParCSRMatrixCreate failed");
  hypre_CSRMatrix* diag = hypre_ParCSRMatrixDiag(m.get());
  hypre_CSRMatrixI(diag) = hypre_CTAlloc(HYPRE_Int, a.rows + 1, HYPRE_MEMORY_HOST);
  if (!hypre_CSRMatrixI(diag)) throw std::runtime_error("hypre_CTAlloc of the row starts failed");
  std::copy(a.start.begin(), a.start.end(), hypre_CSRMatrixI(diag));
  hypre_CSRMatrixJ(diag) = a.column.data();
  hypre_CSRMatrixData(diag) = a.value.data();
  check(hypre_CSRMatrixSetDataOwner(diag, 0), "hypre_CSRMatrixSetDataOwner");
  check(hypre_CSRMatrixInitialize(hypre_ParCSRMatrixOffd(m.get())), "hypre_CSRMatrixInitialize (off-process block)");
  check(hypre_ParCSRMatrixSetNumNonzeros(m.get()), "hypre_ParCSRMatrixSetNumNonzeros");
  return m;
}

struct VectorDeleter {
  void operator()(hypre_IJVector_struct* v) const { HYPRE_IJVectorDestroy(v); }
};
struct SolverDeleter {
  void operator()(hypre_Solver_struct* s) const { HYPRE_BoomerAMGDestroy(s); }
};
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

// One process owns every row: a ParCSR matrix is its "diag" block, the "offd"
// block (couplings to other processes) is empty.
CsrMatrix copy_local(hypre_ParCSRMatrix* m, const char* what) {
  if (hypre_CSRMatrixNumCols(hypre_ParCSRMatrixOffd(m)) != 0)
    throw std::logic_error(std::string("AMG: ") + what + " couples to other processes");
  hypre_CSRMatrix* d = hypre_ParCSRMatrixDiag(m);
  CsrMatrix c;
  c.rows = hypre_CSRMatrixNumRows(d);
  c.cols = hypre_CSRMatrixNumCols(d);
  const HYPRE_Int* start = hypre_CSRMatrixI(d);
  const HYPRE_Int* column = hypre_CSRMatrixJ(d);
  const HYPRE_Real* value = hypre_CSRMatrixData(d);
  const HYPRE_Int nnz = start[c.rows];
  c.start.assign(start, start + c.rows + 1);
  c.column.assign(column, column + nnz);
  c.value.assign(value, value + nnz);
  return c;
}

using RowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
using ColumnMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

// Eigen form of a CSR matrix, columns sorted in each row (hypre lists the diagonal
// first; Eigen's sums merge sorted rows): the storage-order round trip sorts.
RowMatrix to_eigen(const CsrMatrix& a) {
  const Eigen::Map<const RowMatrix> view(a.rows, a.cols, static_cast<int>(a.value.size()), a.start.data(),
                                         a.column.data(), a.value.data());
  const ColumnMatrix by_columns = view;
  return RowMatrix(by_columns);
}

// Row j of B = column j of B (symmetric): B_ji = B_ij = w_i (delta_ij - gamma J_ij),
// the diagonal entry first (hypre's requirement). `b` keeps its storage.
void fill_newton_matrix(const SparseMatrixCsc& jacobian, const std::vector<double>& weights, double gamma,
                        CsrMatrix& b) {
  const Eigen::Index n = jacobian.rows();
  const std::int64_t* outer = jacobian.outerIndexPtr();
  const std::int64_t* inner = jacobian.innerIndexPtr();
  const double* jv = jacobian.valuePtr();
  b.rows = b.cols = static_cast<int>(n);
  b.start.resize(n + 1);
  for (Eigen::Index j = 0; j <= n; ++j) b.start[j] = static_cast<int>(outer[j]);
  b.column.resize(jacobian.nonZeros());
  b.value.resize(jacobian.nonZeros());
  std::atomic<long> missing_diagonal{-1};
#pragma omp parallel for schedule(static) if (n >= kThreadedHeatRows)
  for (Eigen::Index j = 0; j < n; ++j) {
    int slot = b.start[j] + 1;
    bool diagonal = false;
    for (std::int64_t e = outer[j]; e < outer[j + 1]; ++e) {
      const auto i = static_cast<int>(inner[e]);
      const double value = weights[i] * ((i == j ? 1.0 : 0.0) - gamma * jv[e]);
      const int at = (i == j) ? b.start[j] : slot++;
      if (i == j) diagonal = true;
      if (at >= b.start[j + 1]) break;  // no diagonal: reported below
      b.column[at] = i;
      b.value[at] = value;
    }
    if (!diagonal) missing_diagonal = static_cast<long>(j);
  }
  if (missing_diagonal >= 0)
    throw std::logic_error("AMG: row " + std::to_string(missing_diagonal.load()) +
                           " of the Newton matrix has no diagonal entry");
}

// A coarse level for retarget(): A_l(gamma) = W_l - gamma K_l on A_l's pattern.
struct CoarseLevel {
  CsrMatrix pattern;                   ///< A_l's rows and columns as hypre built them (no values)
  std::vector<double> mass, coupling;  ///< W_l and K_l on that pattern
};

// W_l (Eigen, sorted rows) scattered onto A_l(gamma_b)'s pattern, and K_l = (W_l - A_l) /
// gamma_b there. P^T W P has no entry outside the pattern of P^T B P (B has W's
// diagonal); one outside would mean the hierarchy is not the Galerkin one assumed.
CoarseLevel split_coarse_operator(const CsrMatrix& a, const RowMatrix& w, double gamma) {
  CoarseLevel c;
  c.pattern.rows = a.rows;
  c.pattern.cols = a.cols;
  c.pattern.start = a.start;
  c.pattern.column = a.column;
  c.mass.assign(a.value.size(), 0.0);
  c.coupling.resize(a.value.size());
  if (w.rows() != a.rows) throw std::logic_error("AMG: W_l and A_l differ in size");
  std::vector<int> slot(a.cols, -1);
  for (int i = 0; i < a.rows; ++i) {
    for (int e = a.start[i]; e < a.start[i + 1]; ++e) slot[a.column[e]] = e;
    for (RowMatrix::InnerIterator it(w, i); it; ++it) {
      const int e = slot[it.col()];
      if (e < 0)
        throw std::logic_error("AMG: P^T W P has entry (" + std::to_string(i) + ", " + std::to_string(it.col()) +
                               ") outside the coarse operator's pattern");
      c.mass[e] = it.value();
    }
    for (int e = a.start[i]; e < a.start[i + 1]; ++e) {
      c.coupling[e] = (c.mass[e] - a.value[e]) / gamma;
      slot[a.column[e]] = -1;
    }
  }
  return c;
}

}  // namespace

struct AmgPreconditioner::Impl {
  int dimension;
  int aggressive_levels = 0;
  HYPRE_BigInt n = 0;
  VectorPtr rhs, solution;  // hypre's setup asks for them; the cycle has its own
  // CSR of B (= CSC of J read column by column, B symmetric, diagonal first in each
  // row as hypre requires); its storage passes from cycle to cycle.
  CsrMatrix fine;
  // The hierarchy, copied out of hypre and cycled on our threads (amg_cycle.hpp).
  std::unique_ptr<AmgCycle> cycle;
  // For another gamma on the same matrix (retarget): B(gamma) = W - gamma K is linear
  // in gamma, and so is every Galerkin operator built from it with the interpolations
  // kept: A_l(gamma) = P^T A_{l-1}(gamma) P = W_l - gamma K_l, with
  //   W_0 = W,  W_{l+1} = P_l^T W_l P_l,  K_l = (W_l - A_l(gamma_b)) / gamma_b,
  // A_l(gamma_b) hypre's operators at the build's gamma_b. The cycle then runs the
  // exact coarse operators of the current Newton matrix; only P is the build's.
  std::vector<CsrMatrix> interpolations;  ///< P_l, as hypre built them
  std::vector<CoarseLevel> coarse;        ///< l >= 1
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
  ready_ = false;  // until the new hierarchy stands
  const auto n = static_cast<HYPRE_BigInt>(jacobian.rows());
  if (jacobian.rows() > std::numeric_limits<HYPRE_Int>::max() ||
      jacobian.nonZeros() > std::numeric_limits<HYPRE_Int>::max())
    throw std::runtime_error("AMG: " + std::to_string(jacobian.nonZeros()) +
                             " non-zeros exceed hypre's 32-bit index range");
  if (static_cast<HYPRE_BigInt>(weights.size()) != n)
    throw std::logic_error("AMG: " + std::to_string(weights.size()) + " weights for " + std::to_string(n) +
                           " unknowns");
  // The previous hierarchy goes first (its memory is reused), handing back B's arrays.
  if (m.cycle) {
    m.fine = m.cycle->release_finest();
    m.cycle.reset();
  }
  CsrMatrix& b = m.fine;
  fill_newton_matrix(jacobian, weights, gamma, b);
  ParCsrPtr matrix = borrow_as_parcsr(b);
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
  check(HYPRE_BoomerAMGSetup(solver, reinterpret_cast<HYPRE_ParCSRMatrix>(matrix.get()), par_vector(m.rhs),
                             par_vector(m.solution)),
        "HYPRE_BoomerAMGSetup");
  // hypre's coarsening and interpolation, our threaded cycle: copy the operators
  // A_l and interpolations P_l out, then let hypre's copies go.
  auto* data = reinterpret_cast<hypre_ParAMGData*>(solver);
  const int levels = hypre_ParAMGDataNumLevels(data);
  std::vector<CsrMatrix> operators, interpolations;
  for (int l = 0; l < levels; ++l) {
    if (l > 0) operators.push_back(copy_local(hypre_ParAMGDataAArray(data)[l], "A_l"));
    if (l + 1 < levels) interpolations.push_back(copy_local(hypre_ParAMGDataPArray(data)[l], "P_l"));
  }
  amg.reset();
  matrix.reset();
  // W_l and K_l for retarget(): the W chain W_{l+1} = P_l^T W_l P_l from the diagonal
  // W_0 (a few products a fine row, against ~80 for the K chain through the 20-entry
  // rows of K_0), then K_l = (W_l - A_l(gamma_b)) / gamma_b. Its rounding,
  // eps (|W_l| / gamma_b + |K_l|), is small against K_l while AMG is active (gamma |J|
  // >= amg_min_stiffness, so gamma_b |K| >> |W|).
  m.coarse.clear();
  m.interpolations = interpolations;
  RowMatrix w(n, n);
  w.reserve(Eigen::VectorXi::Constant(n, 1));
  for (HYPRE_BigInt i = 0; i < n; ++i) w.insert(i, i) = weights[i];
  for (std::size_t l = 0; l < m.interpolations.size(); ++l) {
    const RowMatrix p = to_eigen(m.interpolations[l]);
    const RowMatrix wp = w * p;
    w = RowMatrix(p.transpose()) * wp;
    m.coarse.push_back(split_coarse_operator(operators[l], w, gamma));
  }
  operators.insert(operators.begin(), std::move(m.fine));
  m.cycle = std::make_unique<AmgCycle>(std::move(operators), std::move(interpolations), omp_get_max_threads(),
                                       kThreadedHeatRows);
  gamma_ = built_gamma_ = gamma;
  ready_ = true;
  ++stats_.setups;
  stats_.setup_seconds += seconds_since(start);
}

void AmgPreconditioner::retarget(const SparseMatrixCsc& jacobian, const std::vector<double>& weights, double gamma) {
  if (!ready_) throw std::logic_error("AmgPreconditioner::retarget before setup");
  const auto start = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  if (jacobian.rows() != m.n) throw std::logic_error("AmgPreconditioner::retarget: the matrix changed size");
  ready_ = false;  // until the new cycle stands
  m.fine = m.cycle->release_finest();
  m.cycle.reset();
  fill_newton_matrix(jacobian, weights, gamma, m.fine);
  std::vector<CsrMatrix> operators;
  operators.push_back(std::move(m.fine));
  for (const CoarseLevel& c : m.coarse) {
    CsrMatrix a = c.pattern;
    a.value.resize(c.mass.size());
    for (std::size_t e = 0; e < a.value.size(); ++e) a.value[e] = c.mass[e] - gamma * c.coupling[e];
    operators.push_back(std::move(a));
  }
  m.cycle =
      std::make_unique<AmgCycle>(std::move(operators), m.interpolations, omp_get_max_threads(), kThreadedHeatRows);
  gamma_ = gamma;
  ready_ = true;
  ++stats_.retargets;
  stats_.retarget_seconds += seconds_since(start);
}

void AmgPreconditioner::apply(const double* r, double* z, const double* in_scale, const double* out_scale) {
  if (!ready_) throw std::logic_error("AmgPreconditioner::apply before setup");
  const auto start = std::chrono::steady_clock::now();
  impl_->cycle->apply(r, z, in_scale, out_scale);
  ++stats_.applications;
  stats_.apply_seconds += seconds_since(start);
}

}  // namespace thermosph
