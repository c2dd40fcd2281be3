#include "thermal/solver/klu_timing.hpp"

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunlinsol/sunlinsol_pcg.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace thermosph {

namespace {
void check(int flag, const char* call) {
  if (flag != 0) throw std::runtime_error(std::string(call) + " failed with flag " + std::to_string(flag));
}
template <class T>
T* check_ptr(T* p, const char* call) {
  if (!p) throw std::runtime_error(std::string(call) + " returned NULL");
  return p;
}

// The handles of one timing call, released in reverse order on every path; the
// context is created first and freed last.
struct Handles {
  SUNContext ctx = nullptr;
  N_Vector x = nullptr, b = nullptr;
  SUNMatrix m = nullptr;
  SUNLinearSolver s = nullptr;
  explicit Handles(sunindextype n) {
    check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
    x = check_ptr(N_VNew_Serial(n, ctx), "N_VNew_Serial");
    b = check_ptr(N_VNew_Serial(n, ctx), "N_VNew_Serial");
    N_VConst(1.0, b);
    N_VConst(0.0, x);
  }
  Handles(const Handles&) = delete;
  Handles& operator=(const Handles&) = delete;
  ~Handles() {
    if (s) SUNLinSolFree(s);
    if (m) SUNMatDestroy(m);
    if (b) N_VDestroy(b);
    if (x) N_VDestroy(x);
    if (ctx) SUNContext_Free(&ctx);
  }
};
}  // namespace

KluTiming time_klu(const SparseMatrixCsc& l, double gamma, int ordering) {
  using Clock = std::chrono::steady_clock;
  SparseMatrixCsc a = -gamma * l;
  for (int j = 0; j < a.outerSize(); ++j) a.coeffRef(j, j) += 1.0;  // diagonal is in the pattern
  a.makeCompressed();
  const sunindextype n = a.rows(), nnz = a.nonZeros();
  Handles h(n);
  h.m = check_ptr(SUNSparseMatrix(n, n, nnz, CSC_MAT, h.ctx), "SUNSparseMatrix");
  std::copy(a.outerIndexPtr(), a.outerIndexPtr() + n + 1, SUNSparseMatrix_IndexPointers(h.m));
  std::copy(a.innerIndexPtr(), a.innerIndexPtr() + nnz, SUNSparseMatrix_IndexValues(h.m));
  std::copy(a.valuePtr(), a.valuePtr() + nnz, SUNSparseMatrix_Data(h.m));
  h.s = check_ptr(SUNLinSol_KLU(h.x, h.m, h.ctx), "SUNLinSol_KLU");
  check(SUNLinSol_KLUSetOrdering(h.s, ordering), "SUNLinSol_KLUSetOrdering");
  check(SUNLinSolInitialize(h.s), "SUNLinSolInitialize");
  KluTiming t;
  auto t0 = Clock::now();
  check(SUNLinSolSetup(h.s, h.m), "SUNLinSolSetup (first)");
  t.first_setup_s = std::chrono::duration<double>(Clock::now() - t0).count();
  t0 = Clock::now();
  check(SUNLinSolSetup(h.s, h.m), "SUNLinSolSetup (refactor)");
  t.refactor_s = std::chrono::duration<double>(Clock::now() - t0).count();
  t0 = Clock::now();
  check(SUNLinSolSolve(h.s, h.m, h.x, h.b, 0.0), "SUNLinSolSolve");
  t.solve_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return t;
}

namespace {
struct PcgData {
  const SparseMatrixCsc* l;
  double gamma;
  std::vector<double> inverse_diagonal;
};
// z = (I - gamma L) v
int apply_newton_matrix(void* data, N_Vector v, N_Vector z) {
  auto* d = static_cast<PcgData*>(data);
  const auto n = static_cast<Eigen::Index>(d->l->rows());
  Eigen::Map<const Eigen::VectorXd> vv(N_VGetArrayPointer(v), n);
  Eigen::Map<Eigen::VectorXd> zz(N_VGetArrayPointer(z), n);
  zz.noalias() = *d->l * vv;
  zz = vv - d->gamma * zz;
  return 0;
}
int jacobi_solve(void* data, N_Vector r, N_Vector z, realtype, int) {
  auto* d = static_cast<PcgData*>(data);
  const double* rr = N_VGetArrayPointer(r);
  double* zz = N_VGetArrayPointer(z);
  for (std::size_t j = 0; j < d->inverse_diagonal.size(); ++j) zz[j] = rr[j] * d->inverse_diagonal[j];
  return 0;
}
}  // namespace

KrylovTiming time_jacobi_pcg(const SparseMatrixCsc& l, double gamma, double tolerance) {
  using Clock = std::chrono::steady_clock;
  const sunindextype n = l.rows();
  PcgData data{&l, gamma, std::vector<double>(n, 1.0)};
  for (int j = 0; j < l.outerSize(); ++j)
    for (SparseMatrixCsc::InnerIterator it(l, j); it; ++it)
      if (it.row() == j) data.inverse_diagonal[j] = 1.0 / (1.0 - gamma * it.value());
  Handles h(n);
  h.s = check_ptr(SUNLinSol_PCG(h.x, SUN_PREC_LEFT, 1000, h.ctx), "SUNLinSol_PCG");
  check(SUNLinSolSetATimes(h.s, &data, apply_newton_matrix), "SUNLinSolSetATimes");
  check(SUNLinSolSetPreconditioner(h.s, &data, nullptr, jacobi_solve), "SUNLinSolSetPreconditioner");
  check(SUNLinSolInitialize(h.s), "SUNLinSolInitialize");
  check(SUNLinSolSetup(h.s, nullptr), "SUNLinSolSetup");
  KrylovTiming t;
  const auto t0 = Clock::now();
  // SUNDIALS' tolerance is on the (preconditioned) residual norm; |b| = sqrt(n).
  check(SUNLinSolSolve(h.s, nullptr, h.x, h.b, tolerance * std::sqrt(static_cast<double>(n))), "SUNLinSolSolve");
  t.solve_s = std::chrono::duration<double>(Clock::now() - t0).count();
  t.iterations = SUNLinSolNumIters(h.s);
  return t;
}

}  // namespace thermosph
