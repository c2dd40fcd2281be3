// Structure of the assembled conduction matrix: CSC pattern = neighbour list +
// diagonal, constants in its null space, M-matrix signs, the seed's raw form when
// normalisation is off, and values-only refresh when the pattern is unchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "thermal/conduction_operator.hpp"

using namespace thermosph;

namespace {
struct Set {
  Array<Vec<2>> x;
  std::vector<double> m, rho, h, k, c;
  NeighbourList list;
  PairKernel<2> kernel;
  typename ConductionOperator<2>::Inputs in;
  explicit Set(unsigned seed, int nx = 15, int ny = 12) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> u(-0.15, 0.15), kk(1.0, 50.0);
    const double dx = 0.01;
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix) {
        x.emplace_back((ix + 0.5 + u(gen)) * dx, (iy + 0.5 + u(gen)) * dx);
        m.push_back(7.8 * dx * dx * 1000);
        rho.push_back(7800.0);
        h.push_back(1.3 * dx);
        k.push_back(kk(gen));
        c.push_back(450.0 + 10 * kk(gen));
      }
    build_neighbour_list<2>(x, static_cast<int>(x.size()), 2.6 * dx, list);
    evaluate_pair_kernel<2>(KernelKind::CubicSpline, x, h, list, kernel);
    in.position = &x;
    in.mass = &m;
    in.density = &rho;
    in.smoothing_length = &h;
    in.conductivity = &k;
    in.specific_heat = &c;
  }
};
}  // namespace

TEST(ConductionOperator, PatternSignsAndNullSpace) {
  Set s(1);
  ConductionOperator<2> op(ConductivityMean::Harmonic, 0.1);
  op.assemble(s.list, s.kernel, s.in);
  const SparseMatrixCsc& l = op.matrix();
  const int n = static_cast<int>(s.x.size());
  ASSERT_EQ(l.rows(), n);
  EXPECT_EQ(l.nonZeros(), static_cast<long>(s.list.entries()) + n);
  EXPECT_TRUE(l.isCompressed());
  std::vector<double> row_sum(n, 0.0);
  double scale = 0.0;
  for (int col = 0; col < n; ++col)
    for (SparseMatrixCsc::InnerIterator it(l, col); it; ++it) {
      row_sum[it.row()] += it.value();
      if (it.row() == col) scale = std::max(scale, std::abs(it.value()));
    }
  for (int j = 0; j < n; ++j) EXPECT_LT(std::abs(row_sum[j]), 1e-12 * scale);  // L 1 = 0: uniform T stays
  for (int col = 0; col < n; ++col)
    for (SparseMatrixCsc::InnerIterator it(l, col); it; ++it) {
      if (it.row() == col)
        EXPECT_LT(it.value(), 0.0);
      else
        EXPECT_GE(it.value(), 0.0);  // M-matrix: no negative off-diagonal
    }
  // Gershgorin bound: twice the largest |diagonal| for rows without boundary terms.
  EXPECT_NEAR(op.spectral_bound(), 2.0 * scale, 0.6 * scale);
}

TEST(ConductionOperator, ValuesRefreshWithoutRebuildingThePattern) {
  Set s(2);
  ConductionOperator<2> op(ConductivityMean::Harmonic, 0.1);
  op.assemble(s.list, s.kernel, s.in);
  EXPECT_TRUE(op.pattern_changed());
  const double before = op.matrix().coeff(5, 5);
  for (auto& k : s.k) k *= 2.0;
  op.assemble(s.list, s.kernel, s.in);
  EXPECT_FALSE(op.pattern_changed());
  EXPECT_NEAR(op.matrix().coeff(5, 5), 2.0 * before, 1e-12 * std::abs(before));
  build_neighbour_list<2>(s.x, static_cast<int>(s.x.size()), 0.026, s.list);  // new version
  evaluate_pair_kernel<2>(KernelKind::CubicSpline, s.x, s.h, s.list, s.kernel);
  op.assemble(s.list, s.kernel, s.in);
  EXPECT_TRUE(op.pattern_changed());
}

TEST(ConductionOperator, RawFormIsTheSeedsEquation19) {
  // normalise = false, arithmetic mean: entry (j,k) = -(1/c_j) m_k/(rho_j rho_k) (k_j + k_k) F_jk
  // with F_jk = r.gradW/(r^2 + eta^2), exactly as written in the seed.
  Set s(3);
  ConductionOperator<2> op(ConductivityMean::Arithmetic, 0.1, false);
  op.assemble(s.list, s.kernel, s.in);
  const int j = 40;
  for (int e = s.list.begin(j); e < s.list.end(j); ++e) {
    const int k = s.list.neighbours[e];
    const Vec<2> r = s.x[j] - s.x[k];
    const double eta = 0.1 * 0.5 * (s.h[j] + s.h[k]);
    const double f = r.dot(s.kernel.grad_w[e]) / (r.squaredNorm() + eta * eta);
    const double expected = -(1.0 / s.c[j]) * s.m[k] / (s.rho[j] * s.rho[k]) * (s.k[j] + s.k[k]) * f;
    EXPECT_NEAR(op.matrix().coeff(j, k), expected, 1e-12 * std::abs(expected));
  }
}

TEST(ConductionOperator, ThreadedProductEqualsTheCscProductAndFollowsNewValues) {
  // From 20 000 rows the second product on the same values runs over a CSR copy of L
  // on all threads: it must give the CSC product, and a re-assembly must not leave it
  // on the old values.
  Set s(4, 160, 130);  // 20 800 particles
  ConductionOperator<2> op(ConductivityMean::Harmonic, 0.1);
  op.assemble(s.list, s.kernel, s.in);
  const int n = static_cast<int>(s.x.size());
  ASSERT_GE(n, 20000);
  std::vector<double> t(n), rate(n);
  for (int j = 0; j < n; ++j) t[j] = 300.0 + 50.0 * std::sin(40.0 * s.x[j].x()) * std::cos(30.0 * s.x[j].y());
  const Eigen::Map<const Eigen::VectorXd> tt(t.data(), n);
  for (int refresh = 0; refresh < 2; ++refresh) {
    const Eigen::VectorXd expected = op.matrix() * tt + Eigen::Map<const Eigen::VectorXd>(op.constant().data(), n);
    const double scale = (op.matrix().cwiseAbs() * tt.cwiseAbs()).maxCoeff();
    for (int call = 0; call < 3; ++call) {  // serial, then the copy is built, then reused
      op.apply(t.data(), rate.data());
      double worst = 0.0;
      for (int j = 0; j < n; ++j) worst = std::max(worst, std::abs(rate[j] - expected[j]));
      EXPECT_LE(worst, 1e-14 * scale) << "refresh " << refresh << ", call " << call;
    }
    for (auto& k : s.k) k *= 1.7;
    op.assemble(s.list, s.kernel, s.in);
  }
}
