#include "thermal/conduction_operator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "sph/thread_team.hpp"

namespace thermosph {

namespace {
// First entry of row j whose column is a ghost (>= n): rows are sorted and ghosts
// come after every real particle.
int real_end(const NeighbourList& list, int j, int n) {
  const auto first = list.neighbours.begin() + list.begin(j), last = list.neighbours.begin() + list.end(j);
  return static_cast<int>(std::lower_bound(first, last, n) - list.neighbours.begin());
}
}  // namespace

template <int D>
void ConductionOperator<D>::build_pattern(const NeighbourList& list) {
  const int n = list.rows();
  std::vector<std::int64_t> col_start(n + 1, 0);
  for (int j = 0; j < n; ++j) col_start[j + 1] = col_start[j] + (real_end(list, j, n) - list.begin(j)) + 1;
  matrix_.resize(n, n);
  matrix_.resizeNonZeros(col_start[n]);
  std::copy(col_start.begin(), col_start.end(), matrix_.outerIndexPtr());
  diagonal_.resize(n);
  std::int64_t* rows = matrix_.innerIndexPtr();
  for (int j = 0; j < n; ++j) {
    std::int64_t pos = col_start[j];
    bool diagonal_done = false;
    for (int e = list.begin(j); e < real_end(list, j, n); ++e) {
      const int k = list.neighbours[e];
      if (!diagonal_done && k > j) {
        diagonal_[j] = pos;
        rows[pos++] = j;
        diagonal_done = true;
      }
      rows[pos++] = k;
    }
    if (!diagonal_done) {
      diagonal_[j] = pos;
      rows[pos++] = j;
    }
  }
  version_ = list.version;
}

template <int D>
void ConductionOperator<D>::assemble(const NeighbourList& list, const PairKernel<D>& kernel, const Inputs& in) {
  const int n = list.rows();
  ++values_version_;
  pattern_changed_ = list.version != version_ || matrix_.rows() != n;
  if (pattern_changed_) build_pattern(list);
  const auto& x = *in.position;
  const auto& m = *in.mass;
  const auto& rho = *in.density;
  const auto& h = *in.smoothing_length;
  const auto& k_cond = *in.conductivity;
  const auto& c = *in.specific_heat;
  const ThermalBoundary* bc = in.boundary;
  auto fixed = [&](int i) { return bc && i < n && bc->fixed[i]; };
  double* values = matrix_.valuePtr();
  const std::int64_t* col_start = matrix_.outerIndexPtr();
  b_.assign(n, 0.0);
  auto parent = [&](int k) { return k < n ? k : (*in.ghost_parent)[k - n]; };
  const std::vector<unsigned char>* active = in.pair_active;
  const std::vector<double>* ring = in.ring_radius;
  // A mirror's parent p couples through column p of row j. On the same side of a plane
  // wall p is nearer j than its mirror, so it is j's neighbour too; a particle pressed
  // past the wall plane breaks that, and the pair (j, mirror of p) is then left out. The
  // test is symmetric (|x_j - R x_p| = |R x_j - x_p|, and the list is symmetric), so is
  // the operator.
  const std::int64_t* pattern_rows = matrix_.innerIndexPtr();
  auto parent_in_pattern = [&](int j, int p) {
    if (p == j) return true;
    const auto first = pattern_rows + col_start[p], last = pattern_rows + col_start[p + 1];
    const auto it = std::lower_bound(first, last, static_cast<std::int64_t>(j));
    return it != last && *it == j;
  };
  auto pair_f = [&](int j, int k, int e) {
    if (active && !(*active)[e]) return 0.0;
    const Vec<D> r = x[j] - x[k];
    const double eta = eta_factor_ * 0.5 * (h[j] + h[k]);
    return r.dot(kernel.grad_w[e]) / (r.squaredNorm() + eta * eta);  // F_jk <= 0
  };
  moment_.assign(n, 1.0);
  if (normalise_) {
    parallel_blocks(n, 0, [&](int begin, int end) {
      for (int j = begin; j < end; ++j) {
        double sum = 0.0;
        for (int e = list.begin(j); e < list.end(j); ++e) {
          const int k = list.neighbours[e], p = parent(k);
          sum -= (m[p] / rho[p]) * (x[j] - x[k]).squaredNorm() * pair_f(j, k, e);
        }
        moment_[j] = sum > 0.0 ? sum / D : 1.0;
      }
    });
  }

  parallel_blocks(n, 0, [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      // Column j: entries (k, j) = L_kj = -a_kj, diagonal L_jj = sum_k a_jk.
      double diag = 0.0, bj = 0.0;
      std::int64_t pos = col_start[j];
      for (int e = list.begin(j); e < list.end(j); ++e) {
        const int k = list.neighbours[e];
        const int kk = parent(k);
        if (k >= n && !parent_in_pattern(j, kk)) continue;
        const double f = pair_f(j, k, e) * 2.0 / (moment_[j] + moment_[kk]);
        const double kj = k_cond[j], kk_cond = k_cond[kk];
        const double kbar = mean_ == ConductivityMean::Harmonic
                                ? (kj + kk_cond > 0 ? 4.0 * kj * kk_cond / (kj + kk_cond) : 0.0)
                                : kj + kk_cond;
        const double common = kbar * f / (rho[j] * rho[k < n ? k : kk]);
        double ring_j = 1.0, ring_k = 1.0;  // rbar / r of each side (axisymmetric)
        if (ring) {
          const double rbar = 0.5 * ((*ring)[j] + (*ring)[kk]);
          ring_j = rbar / (*ring)[j];
          ring_k = rbar / (*ring)[kk];
        }
        const double a_jk = ring_j * m[k < n ? k : kk] * common / c[j];
        if (k < n) {
          if (pos == diagonal_[j]) ++pos;  // the diagonal slot sits before the first k > j
          const double a_kj = ring_k * m[j] * common / c[k];
          values[pos++] = fixed(k) ? 0.0 : -a_kj;
          diag += a_jk;
        } else {
          // Mirror particle, T_g = s T_p + o: a_jg (T_j - T_g) = a_jg T_j - s a_jg T_p
          // - a_jg o. The T_p part is in column p (added below, after this pass);
          // the offset goes to b (Dirichlet: s = -1, o = 2 T_w; insulated: s = 1, o = 0).
          diag += a_jk;
          bj -= a_jk * (*in.ghost_offset)[k - n];
        }
      }
      if (bc) {
        const double per_heat_capacity = bc->surface_length[j] / (m[j] * c[j]);
        diag -= bc->convection_h[j] * per_heat_capacity;
        bj += (bc->convection_h[j] * bc->convection_t_inf[j] + bc->flux[j]) * per_heat_capacity;
      }
      if (in.source) bj += (*in.source)[j] / c[j];
      values[diagonal_[j]] = fixed(j) ? 0.0 : diag;
      b_[j] = fixed(j) ? 0.0 : bj;
    }
  });

  // Mirror-wall coupling to the parent: L_jp += a_jg. Serial: several ghosts of
  // one row may share a parent column entry.
  if (in.ghost_parent && !in.ghost_parent->empty()) {
    for (int j = 0; j < n; ++j) {
      if (fixed(j)) continue;
      for (int e = real_end(list, j, n); e < list.end(j); ++e) {
        const int g = list.neighbours[e], p = parent(g);
        if (!parent_in_pattern(j, p)) continue;  // left out above too
        const double f = pair_f(j, g, e) * 2.0 / (moment_[j] + moment_[p]);
        const double kj = k_cond[j], kp = k_cond[p];
        const double kbar =
            mean_ == ConductivityMean::Harmonic ? (kj + kp > 0 ? 4.0 * kj * kp / (kj + kp) : 0.0) : kj + kp;
        const double ring_j = ring ? 0.5 * ((*ring)[j] + (*ring)[p]) / (*ring)[j] : 1.0;
        const double a_jg = ring_j * m[p] * kbar * f / (rho[j] * rho[p] * c[j]);
        // Entry (row j, column p).
        std::int64_t where = -1;
        if (p == j) {
          where = diagonal_[j];
        } else {
          const auto first = pattern_rows + col_start[p], last = pattern_rows + col_start[p + 1];
          where = std::lower_bound(first, last, static_cast<std::int64_t>(j)) - pattern_rows;
        }
        values[where] -= (*in.ghost_sign)[g - n] * a_jg;
      }
    }
  }
}

template <int D>
void ConductionOperator<D>::apply(const double* temperature, double* rate) const {
  const int n = static_cast<int>(matrix_.rows());
  if (n >= kThreadedHeatRows && values_version_ != 0 && values_version_ == last_apply_version_ &&
      matrix_.nonZeros() <= std::numeric_limits<int>::max()) {
    if (csr_version_ != values_version_) {
      csr_ = matrix_;  // Eigen's storage-order conversion: the CSR copy
      csr_version_ = values_version_;
    }
    const int* start = csr_.outerIndexPtr();
    const int* column = csr_.innerIndexPtr();
    const double* value = csr_.valuePtr();
    const double* b = b_.data();
    parallel_blocks(n, 0, [&](int begin, int end) {
      for (int i = begin; i < end; ++i) {
        double acc = 0.0;
        for (int e = start[i]; e < start[i + 1]; ++e) acc += value[e] * temperature[column[e]];
        rate[i] = acc + b[i];  // as the CSC path: product, then b
      }
    });
    return;
  }
  last_apply_version_ = values_version_;
  Eigen::Map<const Eigen::VectorXd> t(temperature, n);
  Eigen::Map<Eigen::VectorXd> out(rate, n);
  Eigen::Map<const Eigen::VectorXd> b(b_.data(), n);
  out.noalias() = matrix_ * t;
  out += b;
}

template <int D>
double ConductionOperator<D>::spectral_bound() const {
  double bound = 0.0;
  for (int j = 0; j < matrix_.outerSize(); ++j) {
    double s = 0.0;
    for (SparseMatrixCsc::InnerIterator it(matrix_, j); it; ++it) s += std::abs(it.value());
    bound = std::max(bound, s);
  }
  return bound;
}

template <int D>
std::vector<unsigned char> detect_surface(const NeighbourList& list, const PairKernel<D>& kernel,
                                          const std::vector<double>& volume, const std::vector<double>& h,
                                          double threshold) {
  std::vector<unsigned char> surface(list.rows(), 0);
  for (int j = 0; j < list.rows(); ++j) {
    Vec<D> g = Vec<D>::Zero();
    for (int e = list.begin(j); e < list.end(j); ++e) g += volume[list.neighbours[e]] * kernel.grad_w[e];
    surface[j] = g.norm() * h[j] > threshold;
  }
  return surface;
}

template class ConductionOperator<1>;
template class ConductionOperator<2>;
template class ConductionOperator<3>;
template std::vector<unsigned char> detect_surface<1>(const NeighbourList&, const PairKernel<1>&,
                                                      const std::vector<double>&, const std::vector<double>&, double);
template std::vector<unsigned char> detect_surface<2>(const NeighbourList&, const PairKernel<2>&,
                                                      const std::vector<double>&, const std::vector<double>&, double);
template std::vector<unsigned char> detect_surface<3>(const NeighbourList&, const PairKernel<3>&,
                                                      const std::vector<double>&, const std::vector<double>&, double);

}  // namespace thermosph
