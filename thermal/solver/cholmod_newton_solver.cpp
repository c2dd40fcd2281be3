#include "thermal/solver/cholmod_newton_solver.hpp"

#include <cholmod.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "thermal/heat_integrator.hpp"

namespace thermosph {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// CHOLMOD reports through Common->status; turn an error into an exception naming the call.
void check_status(const cholmod_common& c, const char* call) {
  if (c.status < CHOLMOD_OK)
    throw std::runtime_error(std::string("CHOLMOD ") + call + " failed (status " + std::to_string(c.status) +
                             (c.status == CHOLMOD_OUT_OF_MEMORY ? ", out of memory" : "") + ")");
}

}  // namespace

// Everything CHOLMOD owns, freed in reverse order of creation.
struct CholmodNewtonSolver::Impl {
  HeatSystem& system;
  const std::vector<double>& weights;
  cholmod_common common{};
  bool started = false;
  cholmod_sparse* lower = nullptr;  ///< lower triangle of B = W A, CSC (stype -1)
  cholmod_factor* factor = nullptr;
  cholmod_dense *solution = nullptr, *work_y = nullptr, *work_e = nullptr;  // cholmod_l_solve2 workspace
  std::vector<SUNDIALS_INDEX_TYPE> lower_source;  ///< for each entry of `lower`: its position in A
  std::vector<double> rhs;                        ///< W b
  std::uint64_t analysed_version = 0;
  SUNDIALS_INDEX_TYPE analysed_rows = -1, analysed_nonzeros = -1;

  Impl(HeatSystem& s, const std::vector<double>& w) : system(s), weights(w) {
    if (!cholmod_l_start(&common)) throw std::runtime_error("CHOLMOD cholmod_l_start failed");
    started = true;
    common.print = 0;  // errors surface as exceptions, not prints
    common.supernodal = CHOLMOD_SUPERNODAL;
    // Nested dissection (METIS) only: on these 2D/3D neighbour graphs it gives less
    // fill than AMD (bench/heat_scaling), and trying both would double the analysis.
    common.nmethods = 1;
    common.method[0].ordering = CHOLMOD_METIS;
    common.postorder = 1;
  }
  ~Impl() {
    if (!started) return;
    cholmod_l_free_dense(&solution, &common);
    cholmod_l_free_dense(&work_y, &common);
    cholmod_l_free_dense(&work_e, &common);
    cholmod_l_free_factor(&factor, &common);
    cholmod_l_free_sparse(&lower, &common);
    cholmod_l_finish(&common);
  }

  // A new pattern: the lower triangle's structure, where each entry comes from in A,
  // a check that W A is symmetric (CHOLMOD reads only one triangle), and the analysis.
  void analyse(SUNMatrix a, CholmodStats& stats) {
    const auto start = std::chrono::steady_clock::now();
    const SUNDIALS_INDEX_TYPE n = SUNSparseMatrix_Columns(a);
    const SUNDIALS_INDEX_TYPE* colptr = SUNSparseMatrix_IndexPointers(a);
    const SUNDIALS_INDEX_TYPE* rowind = SUNSparseMatrix_IndexValues(a);
    const double* values = SUNSparseMatrix_Data(a);
    if (SUNSparseMatrix_SparseType(a) != CSC_MAT) throw std::logic_error("CHOLMOD solver: expected a CSC matrix");
    if (static_cast<SUNDIALS_INDEX_TYPE>(weights.size()) != n)
      throw std::logic_error("CHOLMOD solver: " + std::to_string(weights.size()) + " weights for " + std::to_string(n) +
                             " unknowns");
    check_symmetric(n, colptr, rowind, values);
    lower_source.clear();
    std::vector<SUNDIALS_INDEX_TYPE> lower_colptr(n + 1, 0), lower_rows;
    for (SUNDIALS_INDEX_TYPE j = 0; j < n; ++j) {
      for (SUNDIALS_INDEX_TYPE k = colptr[j]; k < colptr[j + 1]; ++k)
        if (rowind[k] >= j) {
          lower_rows.push_back(rowind[k]);
          lower_source.push_back(k);
        }
      lower_colptr[j + 1] = static_cast<SUNDIALS_INDEX_TYPE>(lower_rows.size());
    }
    cholmod_l_free_factor(&factor, &common);
    cholmod_l_free_sparse(&lower, &common);
    lower = cholmod_l_allocate_sparse(n, n, lower_rows.size(), /*sorted*/ 1, /*packed*/ 1, /*stype*/ -1, CHOLMOD_REAL,
                                      &common);
    check_status(common, "cholmod_l_allocate_sparse");
    if (!lower) throw std::runtime_error("CHOLMOD cholmod_l_allocate_sparse returned no matrix");
    std::copy(lower_colptr.begin(), lower_colptr.end(), static_cast<SUNDIALS_INDEX_TYPE*>(lower->p));
    std::copy(lower_rows.begin(), lower_rows.end(), static_cast<SUNDIALS_INDEX_TYPE*>(lower->i));
    // Sorted only if A's columns are (Eigen's compressed CSC is): CHOLMOD checks nothing.
    lower->sorted = std::is_sorted(lower_rows.begin(), lower_rows.end()) ? 1 : 0;
    for (SUNDIALS_INDEX_TYPE j = 0; j < n && lower->sorted; ++j)
      lower->sorted = std::is_sorted(lower_rows.begin() + lower_colptr[j], lower_rows.begin() + lower_colptr[j + 1]);
    fill_values(values);
    factor = cholmod_l_analyze(lower, &common);
    check_status(common, "cholmod_l_analyze");
    if (!factor) throw std::runtime_error("CHOLMOD cholmod_l_analyze returned no factor");
    analysed_version = system.pattern_version();
    analysed_rows = n;
    analysed_nonzeros = colptr[n];
    rhs.assign(n, 0.0);
    ++stats.analyses;
    stats.analyse_seconds += seconds_since(start);
    stats.factor_nonzeros = common.lnz;
    stats.factor_flops = common.fl;
  }

  // max |(W A)_ij - (W A)_ji| over the matrix, relative to max |(W A)_ij|.
  void check_symmetric(SUNDIALS_INDEX_TYPE n, const SUNDIALS_INDEX_TYPE* colptr, const SUNDIALS_INDEX_TYPE* rowind,
                       const double* values) const {
    // Transpose by counting: entries of row r, in column order.
    std::vector<SUNDIALS_INDEX_TYPE> rowptr(n + 1, 0);
    for (SUNDIALS_INDEX_TYPE k = 0; k < colptr[n]; ++k) ++rowptr[rowind[k] + 1];
    for (SUNDIALS_INDEX_TYPE r = 0; r < n; ++r) rowptr[r + 1] += rowptr[r];
    std::vector<SUNDIALS_INDEX_TYPE> next(rowptr.begin(), rowptr.end() - 1), cols(colptr[n]);
    std::vector<double> tvals(colptr[n]);
    for (SUNDIALS_INDEX_TYPE j = 0; j < n; ++j)
      for (SUNDIALS_INDEX_TYPE k = colptr[j]; k < colptr[j + 1]; ++k) {
        const SUNDIALS_INDEX_TYPE slot = next[rowind[k]]++;
        cols[slot] = j;
        tvals[slot] = weights[rowind[k]] * values[k];  // (W A)_{rowind[k], j}
      }
    // Column j of W A against row j of W A: same positions, same values.
    double worst = 0.0, largest = 0.0;
    for (SUNDIALS_INDEX_TYPE j = 0; j < n; ++j) {
      if (colptr[j + 1] - colptr[j] != rowptr[j + 1] - rowptr[j])
        throw std::runtime_error("CHOLMOD solver: the Newton matrix's pattern is not symmetric (column " +
                                 std::to_string(j) + ")");
      std::vector<std::pair<SUNDIALS_INDEX_TYPE, double>> col, row;
      for (SUNDIALS_INDEX_TYPE k = colptr[j]; k < colptr[j + 1]; ++k)
        col.emplace_back(rowind[k], weights[rowind[k]] * values[k]);
      for (SUNDIALS_INDEX_TYPE k = rowptr[j]; k < rowptr[j + 1]; ++k) row.emplace_back(cols[k], tvals[k]);
      std::sort(col.begin(), col.end());
      std::sort(row.begin(), row.end());
      for (std::size_t e = 0; e < col.size(); ++e) {
        if (col[e].first != row[e].first)
          throw std::runtime_error("CHOLMOD solver: the Newton matrix's pattern is not symmetric (column " +
                                   std::to_string(j) + ")");
        worst = std::max(worst, std::abs(col[e].second - row[e].second));
        largest = std::max(largest, std::abs(col[e].second));
      }
    }
    if (worst > 1e-10 * largest)
      throw std::runtime_error("CHOLMOD solver: W (I - gamma J) is not symmetric (max asymmetry " +
                               std::to_string(worst / largest) +
                               " of the largest entry): the heat system's symmetric_weights are wrong");
  }

  // B_ij = w_i A_ij on the lower triangle.
  void fill_values(const double* values) {
    auto* out = static_cast<double*>(lower->x);
    const auto* rows = static_cast<const SUNDIALS_INDEX_TYPE*>(lower->i);
    for (std::size_t e = 0; e < lower_source.size(); ++e) out[e] = weights[rows[e]] * values[lower_source[e]];
  }
};

CholmodNewtonSolver::CholmodNewtonSolver(SUNContext context, HeatSystem& system, const std::vector<double>& weights)
    : impl_(std::make_unique<Impl>(system, weights)) {
  handle_ = SUNLinSolNewEmpty(context);
  if (!handle_) throw std::runtime_error("SUNLinSolNewEmpty returned NULL");
  handle_->content = this;
  handle_->ops->gettype = [](SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; };
  handle_->ops->getid = [](SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; };
  handle_->ops->initialize = [](SUNLinearSolver) { return SUNLS_SUCCESS; };
  handle_->ops->setup = &CholmodNewtonSolver::setup;
  handle_->ops->solve = &CholmodNewtonSolver::solve;
  handle_->ops->lastflag = [](SUNLinearSolver) -> sunindextype { return 0; };
  // The shell is freed by this object's destructor, never through CVODE.
  handle_->ops->free = [](SUNLinearSolver) { return SUNLS_SUCCESS; };
}

CholmodNewtonSolver::~CholmodNewtonSolver() {
  if (handle_) {
    handle_->content = nullptr;
    SUNLinSolFreeEmpty(handle_);
  }
}

void CholmodNewtonSolver::rethrow_error() {
  if (error_) {
    auto e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

// One CVODE setup: analyse if the pattern is new, then refactor B = W A numerically.
int CholmodNewtonSolver::setup(SUNLinearSolver s, SUNMatrix a) {
  auto* self = static_cast<CholmodNewtonSolver*>(s->content);
  Impl& m = *self->impl_;
  try {
    const SUNDIALS_INDEX_TYPE n = SUNSparseMatrix_Columns(a);
    if (!m.factor || m.analysed_version != m.system.pattern_version() || m.analysed_rows != n ||
        m.analysed_nonzeros != SUNSparseMatrix_IndexPointers(a)[n])
      m.analyse(a, self->stats_);
    else
      m.fill_values(SUNSparseMatrix_Data(a));
    const auto start = std::chrono::steady_clock::now();
    cholmod_l_factorize(m.lower, m.factor, &m.common);
    check_status(m.common, "cholmod_l_factorize");
    ++self->stats_.factorisations;
    self->stats_.factorise_seconds += seconds_since(start);
    // W - gamma K is positive definite for a conduction operator; if not, say so
    // recoverably: CVODE retries with a smaller step (smaller gamma).
    if (m.common.status == CHOLMOD_NOT_POSDEF) return SUNLS_PACKAGE_FAIL_REC;
    return SUNLS_SUCCESS;
  } catch (...) {
    self->error_ = std::current_exception();
    return SUNLS_PACKAGE_FAIL_UNREC;
  }
}

// A x = b  <=>  (W A) x = W b.
int CholmodNewtonSolver::solve(SUNLinearSolver s, SUNMatrix, N_Vector x, N_Vector b, realtype) {
  auto* self = static_cast<CholmodNewtonSolver*>(s->content);
  Impl& m = *self->impl_;
  try {
    const auto start = std::chrono::steady_clock::now();
    const double* bb = N_VGetArrayPointer(b);
    const std::size_t n = m.rhs.size();
    for (std::size_t j = 0; j < n; ++j) m.rhs[j] = m.weights[j] * bb[j];
    cholmod_dense rhs{};
    rhs.nrow = n;
    rhs.ncol = 1;
    rhs.nzmax = n;
    rhs.d = n;
    rhs.x = m.rhs.data();
    rhs.xtype = CHOLMOD_REAL;
    rhs.dtype = CHOLMOD_DOUBLE;
    const int ok =
        cholmod_l_solve2(CHOLMOD_A, m.factor, &rhs, nullptr, &m.solution, nullptr, &m.work_y, &m.work_e, &m.common);
    check_status(m.common, "cholmod_l_solve2");
    if (!ok || !m.solution) throw std::runtime_error("CHOLMOD cholmod_l_solve2 returned no solution");
    const auto* xx = static_cast<const double*>(m.solution->x);
    std::copy(xx, xx + n, N_VGetArrayPointer(x));
    ++self->stats_.solves;
    self->stats_.solve_seconds += seconds_since(start);
    return SUNLS_SUCCESS;
  } catch (...) {
    self->error_ = std::current_exception();
    return SUNLS_PACKAGE_FAIL_UNREC;
  }
}

}  // namespace thermosph
