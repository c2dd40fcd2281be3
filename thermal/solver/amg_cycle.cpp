#include "thermal/solver/amg_cycle.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace thermosph {

namespace {

// The coarsest operator is solved densely when it is small (BoomerAMG coarsens to a
// handful of rows). When coarsening stalls (a strongly diagonally dominant B: small
// gamma, or few strong couplings) the coarsest level can be large; it is then the
// kind of matrix Gauss-Seidel solves fast, and kCoarseSweeps symmetric pairs of
// sweeps from zero stand in for the solve: a fixed polynomial in the symmetric
// (SSOR-type) smoother, so the cycle stays symmetric positive definite.
constexpr int kLargestDenseCoarse = 4000;
constexpr int kCoarseSweeps = 4;

void check_shape(const CsrMatrix& m, const std::string& what) {
  if (static_cast<int>(m.start.size()) != m.rows + 1 || m.start.front() != 0 ||
      m.start.back() != static_cast<int>(m.column.size()) || m.column.size() != m.value.size())
    throw std::invalid_argument("AMG cycle: " + what + " is not a consistent CSR matrix");
  for (int c : m.column)
    if (c < 0 || c >= m.cols) throw std::invalid_argument("AMG cycle: " + what + " has a column out of range");
}

// P^T as CSR (counting sort by column), for the restriction as a row gather.
CsrMatrix transpose(const CsrMatrix& p) {
  CsrMatrix t;
  t.rows = p.cols;
  t.cols = p.rows;
  t.start.assign(t.rows + 1, 0);
  for (int c : p.column) ++t.start[c + 1];
  for (int i = 0; i < t.rows; ++i) t.start[i + 1] += t.start[i];
  t.column.resize(p.column.size());
  t.value.resize(p.value.size());
  std::vector<int> next(t.start.begin(), t.start.end() - 1);
  for (int i = 0; i < p.rows; ++i)
    for (int e = p.start[i]; e < p.start[i + 1]; ++e) {
      const int slot = next[p.column[e]]++;
      t.column[slot] = i;
      t.value[slot] = p.value[e];
    }
  return t;
}

// The cycle reads its matrices in single precision (a preconditioner needs no more;
// the arithmetic stays double): a memory-bound sweep reads 8 bytes a non-zero
// instead of 12. Rounding keeps A symmetric and R = P^T exactly, so the cycle stays
// symmetric. Each row lists its in-block columns first, then the others (`split`),
// so the smoother has no branch in its inner loop.
// The diagonal is kept apart, in double, and compensated for the rounding of its
// row's off-diagonal entries: d_i = sum_j a_ij - sum_{j != i} fl(a_ij), so A_f 1 = A 1
// exactly (to double rounding). For the SPD M-matrices here (B = W - gamma K, K a
// weighted graph Laplacian) A_f is then the same form with each coupling weight moved
// by at most 6e-8 of itself: still symmetric positive definite however stiff
// (gamma |K|) the system; without it, rounding would shift the smooth modes by
// 6e-8 gamma |K_ii|, of order w_i at gamma |J_ii| ~ 1e7.
struct CsrFloat {
  int rows = 0;
  std::vector<int> start, split, column;
  std::vector<float> value;      // the diagonal's slot holds 0 in an operator
  std::vector<double> diagonal;  // operators only: the compensated diagonal
};

// Takes the pattern (moved, no copy) and rounds the values; the caller keeps or
// drops the double values. `is_operator`: split off the compensated diagonal.
CsrFloat to_float(CsrMatrix&& m, bool is_operator) {
  CsrFloat f;
  f.rows = m.rows;
  f.value.assign(m.value.begin(), m.value.end());
  if (is_operator) {
    f.diagonal.assign(m.rows, 0.0);
    for (int i = 0; i < m.rows; ++i)
      for (int e = m.start[i]; e < m.start[i + 1]; ++e) {
        f.diagonal[i] += m.value[e];
        if (m.column[e] == i)
          f.value[e] = 0.0f;
        else
          f.diagonal[i] -= static_cast<double>(f.value[e]);
      }
  }
  f.start = std::move(m.start);
  f.column = std::move(m.column);
  f.split.assign(f.start.begin() + 1, f.start.end());
  return f;
}

struct Level {
  CsrFloat af, p, restriction;        // p, restriction: to and from the next coarser level
  std::vector<double> double_values;  // finest level: A's double storage, for release_finest
  int blocks = 1;
  std::vector<int> bounds;  // rows of block k: [bounds[k], bounds[k+1])
  std::vector<double> inverse_l1_diagonal;
  std::vector<double> x, b, r, x_old;
  bool threaded = false;
};

}  // namespace

struct AmgCycle::Impl {
  std::vector<Level> levels;
  Eigen::LLT<Eigen::MatrixXd> coarse;
  bool dense_coarse = true;

  // One Gauss-Seidel sweep over block k, forward or backward: for each row
  //   x_i += (b_i - sum_j a_ij x_j) / (D_l1)_ii,
  // x_j read in place inside the block and from the sweep's start (x_old) outside.
  static void sweep_block(Level& lv, int k, bool forward) {
    const int r0 = lv.bounds[k], r1 = lv.bounds[k + 1];
    const int* start = lv.af.start.data();
    const int* split = lv.af.split.data();
    const int* column = lv.af.column.data();
    const float* value = lv.af.value.data();
    double* x = lv.x.data();
    const double* x_old = lv.x_old.data();
    const double* b = lv.b.data();
    const double* inv = lv.inverse_l1_diagonal.data();
    const double* d = lv.af.diagonal.data();
    const int first = forward ? r0 : r1 - 1, end = forward ? r1 : r0 - 1, step = forward ? 1 : -1;
    for (int i = first; i != end; i += step) {
      double s = b[i] - d[i] * x[i];
      for (int e = start[i]; e < split[i]; ++e) s -= value[e] * x[column[e]];
      for (int e = split[i]; e < start[i + 1]; ++e) s -= value[e] * x_old[column[e]];
      x[i] += s * inv[i];
    }
  }

  static void smooth(Level& lv, bool forward) {
    if (lv.blocks == 1) {
      sweep_block(lv, 0, forward);
      return;
    }
    const int n = lv.af.rows;
    double* x_old = lv.x_old.data();
    const double* x = lv.x.data();
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i) x_old[i] = x[i];
      // One block per iteration, every block run whatever threads the runtime gives.
#pragma omp parallel for schedule(static, 1) num_threads(lv.blocks)
    for (int k = 0; k < lv.blocks; ++k) sweep_block(lv, k, forward);
  }

  // r = b - A x, then b_coarse = P^T r.
  static void restrict_residual(Level& lv, Level& coarse_level) {
    const int n = lv.af.rows;
    const int* start = lv.af.start.data();
    const int* column = lv.af.column.data();
    const float* value = lv.af.value.data();
    const double* x = lv.x.data();
    const double* b = lv.b.data();
    const double* d = lv.af.diagonal.data();
    double* r = lv.r.data();
#pragma omp parallel for schedule(static) if (lv.threaded)
    for (int i = 0; i < n; ++i) {
      double s = b[i] - d[i] * x[i];
      for (int e = start[i]; e < start[i + 1]; ++e) s -= value[e] * x[column[e]];
      r[i] = s;
    }
    const CsrFloat& rt = lv.restriction;
    double* bc = coarse_level.b.data();
    double* xc = coarse_level.x.data();
#pragma omp parallel for schedule(static) if (lv.threaded)
    for (int i = 0; i < rt.rows; ++i) {
      double s = 0.0;
      for (int e = rt.start[i]; e < rt.start[i + 1]; ++e) s += rt.value[e] * r[rt.column[e]];
      bc[i] = s;
      xc[i] = 0.0;
    }
  }

  // x += P x_coarse.
  static void prolong(Level& lv, const Level& coarse_level) {
    const CsrFloat& p = lv.p;
    const double* xc = coarse_level.x.data();
    double* x = lv.x.data();
#pragma omp parallel for schedule(static) if (lv.threaded)
    for (int i = 0; i < p.rows; ++i) {
      double s = 0.0;
      for (int e = p.start[i]; e < p.start[i + 1]; ++e) s += p.value[e] * xc[p.column[e]];
      x[i] += s;
    }
  }
};

AmgCycle::AmgCycle(std::vector<CsrMatrix> operators, std::vector<CsrMatrix> interpolations, int threads,
                   int threaded_rows)
    : impl_(std::make_unique<Impl>()) {
  if (operators.empty()) throw std::invalid_argument("AMG cycle: no levels");
  if (interpolations.size() + 1 != operators.size())
    throw std::invalid_argument("AMG cycle: " + std::to_string(operators.size()) + " levels need " +
                                std::to_string(operators.size() - 1) + " interpolations, got " +
                                std::to_string(interpolations.size()));
  const int levels = static_cast<int>(operators.size());
  for (int l = 0; l < levels; ++l) {
    const CsrMatrix& a = operators[l];
    check_shape(a, "A_" + std::to_string(l));
    if (a.rows != a.cols) throw std::invalid_argument("AMG cycle: A_" + std::to_string(l) + " is not square");
    if (l + 1 < levels) {
      const CsrMatrix& p = interpolations[l];
      check_shape(p, "P_" + std::to_string(l));
      if (p.rows != a.rows || p.cols != operators[l + 1].rows)
        throw std::invalid_argument("AMG cycle: P_" + std::to_string(l) + " does not map level " +
                                    std::to_string(l + 1) + " to level " + std::to_string(l));
    }
  }
  const CsrMatrix& ac = operators.back();
  impl_->dense_coarse = ac.rows <= kLargestDenseCoarse;
  if (impl_->dense_coarse) {
    Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(ac.rows, ac.rows);
    for (int i = 0; i < ac.rows; ++i)
      for (int e = ac.start[i]; e < ac.start[i + 1]; ++e) dense(i, ac.column[e]) += ac.value[e];
    impl_->coarse.compute(dense);
    if (impl_->coarse.info() != Eigen::Success)
      throw std::invalid_argument("AMG cycle: the coarsest operator (" + std::to_string(ac.rows) +
                                  " rows) is not symmetric positive definite");
  }

  impl_->levels.resize(levels);
  for (int l = 0; l < levels; ++l) {
    Level& lv = impl_->levels[l];
    CsrMatrix& a = operators[l];
    const int n = a.rows;
    lv.threaded = threads > 1 && n >= threaded_rows;
    lv.blocks = lv.threaded ? threads : 1;
    lv.bounds.resize(lv.blocks + 1);
    for (int k = 0; k <= lv.blocks; ++k) lv.bounds[k] = static_cast<int>(static_cast<long long>(n) * k / lv.blocks);
      // Each row's in-block columns first (in place, on the double values).
#pragma omp parallel for schedule(static, 1) num_threads(lv.blocks) if (lv.threaded)
    for (int k = 0; k < lv.blocks; ++k) {
      const int r0 = lv.bounds[k], r1 = lv.bounds[k + 1];
      for (int i = r0; i < r1; ++i) {
        int inside = a.start[i];
        for (int e = a.start[i]; e < a.start[i + 1]; ++e)
          if (a.column[e] >= r0 && a.column[e] < r1) {
            std::swap(a.column[e], a.column[inside]);
            std::swap(a.value[e], a.value[inside]);
            ++inside;
          }
      }
    }
    if (l + 1 < levels) {
      CsrMatrix& p = interpolations[l];
      lv.restriction = to_float(transpose(p), false);
      lv.p = to_float(std::move(p), false);
    }
    lv.af = to_float(std::move(a), true);
    // The l1 diagonal of the rounded operator: (D_l1)_ii = d_i + sum_{j outside} |fl(a_ij)|.
    lv.inverse_l1_diagonal.assign(n, 0.0);
    int bad_row = -1;
    for (int k = 0; k < lv.blocks; ++k)
      for (int i = lv.bounds[k]; i < lv.bounds[k + 1]; ++i) {
        int inside = lv.af.start[i];
        while (inside < lv.af.start[i + 1] && lv.af.column[inside] >= lv.bounds[k] &&
               lv.af.column[inside] < lv.bounds[k + 1])
          ++inside;
        lv.af.split[i] = inside;
        double outside = 0.0;
        for (int e = inside; e < lv.af.start[i + 1]; ++e) outside += std::abs(static_cast<double>(lv.af.value[e]));
        if (!(lv.af.diagonal[i] > 0.0) && bad_row < 0) bad_row = i;
        lv.inverse_l1_diagonal[i] = 1.0 / (lv.af.diagonal[i] + outside);
      }
    if (bad_row >= 0)
      throw std::invalid_argument("AMG cycle: A_" + std::to_string(l) + " row " + std::to_string(bad_row) +
                                  " has a non-positive diagonal (after compensating the rounding of its couplings)");
    if (l == 0) lv.double_values = std::move(a.value);
    a = CsrMatrix{};
    lv.x.assign(n, 0.0);
    lv.b.assign(n, 0.0);
    if (l + 1 < levels) lv.r.assign(n, 0.0);
    if (lv.blocks > 1) lv.x_old.assign(n, 0.0);
  }
}

AmgCycle::~AmgCycle() = default;

CsrMatrix AmgCycle::release_finest() {
  if (impl_->levels.empty()) throw std::logic_error("AMG cycle: finest operator already released");
  Level& fine = impl_->levels.front();
  CsrMatrix finest;
  finest.rows = finest.cols = fine.af.rows;
  finest.start = std::move(fine.af.start);
  finest.column = std::move(fine.af.column);
  finest.value = std::move(fine.double_values);  // storage only: the next build refills all three
  impl_->levels.clear();
  return finest;
}

void AmgCycle::apply(const double* r, double* z, const double* in_scale, const double* out_scale) {
  std::vector<Level>& lvs = impl_->levels;
  if (lvs.empty()) throw std::logic_error("AMG cycle: applied after its finest operator was released");
  const int last = static_cast<int>(lvs.size()) - 1;
  Level& fine = lvs.front();
  const int n = fine.af.rows;
  double* b0 = fine.b.data();
  double* x0 = fine.x.data();
#pragma omp parallel for schedule(static) if (fine.threaded)
  for (int i = 0; i < n; ++i) {
    b0[i] = in_scale ? in_scale[i] * r[i] : r[i];
    x0[i] = 0.0;
  }
  for (int l = 0; l < last; ++l) {
    Impl::smooth(lvs[l], true);
    Impl::restrict_residual(lvs[l], lvs[l + 1]);
  }
  Level& coarsest = lvs[last];
  if (impl_->dense_coarse) {
    Eigen::Map<Eigen::VectorXd> xc(coarsest.x.data(), coarsest.af.rows);
    xc = impl_->coarse.solve(Eigen::Map<const Eigen::VectorXd>(coarsest.b.data(), coarsest.af.rows));
  } else {
    std::fill(coarsest.x.begin(), coarsest.x.end(), 0.0);
    for (int sweep = 0; sweep < kCoarseSweeps; ++sweep) {
      Impl::smooth(coarsest, true);
      Impl::smooth(coarsest, false);
    }
  }
  for (int l = last - 1; l >= 0; --l) {
    Impl::prolong(lvs[l], lvs[l + 1]);
    Impl::smooth(lvs[l], false);
  }
#pragma omp parallel for schedule(static) if (fine.threaded)
  for (int i = 0; i < n; ++i) z[i] = out_scale ? out_scale[i] * x0[i] : x0[i];
}

}  // namespace thermosph
