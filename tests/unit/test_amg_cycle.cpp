// The threaded multigrid V-cycle (thermal/solver/amg_cycle.hpp) and the AMG
// preconditioner that feeds it BoomerAMG's hierarchy: PCG needs a symmetric positive
// definite preconditioner, for any split of the smoother into thread blocks; a
// multigrid cycle must contract the error by a resolution-independent factor; bad
// hierarchies are refused with the level named.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Sparse>
#include <cmath>
#include <cstdio>
#include <random>

#include "thermal/solver/amg_cycle.hpp"
#include "thermal/solver/amg_preconditioner.hpp"

using namespace thermosph;

namespace {

using RowMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

CsrMatrix to_csr(const RowMatrix& m) {
  RowMatrix c = m;
  c.makeCompressed();
  CsrMatrix out;
  out.rows = static_cast<int>(c.rows());
  out.cols = static_cast<int>(c.cols());
  out.start.assign(c.outerIndexPtr(), c.outerIndexPtr() + c.rows() + 1);
  out.column.assign(c.innerIndexPtr(), c.innerIndexPtr() + c.nonZeros());
  out.value.assign(c.valuePtr(), c.valuePtr() + c.nonZeros());
  return out;
}

// 1D Poisson, Dirichlet ends: A = tridiag(-1, 2, -1), n = 2 m + 1 fine points; P is
// linear interpolation from the m odd points; A_c = P^T A P (Galerkin).
struct TwoGrid {
  RowMatrix a, p, ac;
  explicit TwoGrid(int m) {
    const int n = 2 * m + 1;
    std::vector<Eigen::Triplet<double>> ta, tp;
    for (int i = 0; i < n; ++i) {
      ta.emplace_back(i, i, 2.0);
      if (i > 0) ta.emplace_back(i, i - 1, -1.0);
      if (i + 1 < n) ta.emplace_back(i, i + 1, -1.0);
    }
    for (int c = 0; c < m; ++c) {
      const int f = 2 * c + 1;
      tp.emplace_back(f, c, 1.0);
      tp.emplace_back(f - 1, c, 0.5);
      tp.emplace_back(f + 1, c, 0.5);
    }
    a.resize(n, n);
    a.setFromTriplets(ta.begin(), ta.end());
    p.resize(n, m);
    p.setFromTriplets(tp.begin(), tp.end());
    ac = RowMatrix(p.transpose()) * a * p;
  }
  AmgCycle cycle(int threads) const { return AmgCycle({to_csr(a), to_csr(ac)}, {to_csr(p)}, threads, 1); }
};

Eigen::VectorXd apply(AmgCycle& cycle, const Eigen::VectorXd& r) {
  Eigen::VectorXd z(r.size());
  cycle.apply(r.data(), z.data(), nullptr, nullptr);
  return z;
}

// Largest error reduction over `cycles` steps of x <- x + V (b - A x), b = 0, from
// a random error: the two-grid / multigrid convergence factor.
template <class Matrix>
double contraction(AmgCycle& cycle, const Matrix& a, int cycles, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> g;
  Eigen::VectorXd e(a.rows());
  for (auto& v : e) v = g(gen);
  double worst = 0.0;
  for (int k = 0; k < cycles; ++k) {
    const double before = e.norm();
    Eigen::VectorXd r = -(a * e);
    e += apply(cycle, r);
    worst = std::max(worst, e.norm() / before);
  }
  return worst;
}

}  // namespace

TEST(AmgCycle, IsSymmetricPositiveDefiniteForAnyBlockSplit) {
  TwoGrid grid(40);  // 81 fine points
  std::mt19937 gen(3);
  std::normal_distribution<double> g;
  for (int threads : {1, 2, 3}) {
    AmgCycle cycle = grid.cycle(threads);
    for (int trial = 0; trial < 5; ++trial) {
      Eigen::VectorXd r1(grid.a.rows()), r2(grid.a.rows());
      for (auto& v : r1) v = g(gen);
      for (auto& v : r2) v = g(gen);
      const Eigen::VectorXd z1 = apply(cycle, r1), z2 = apply(cycle, r2);
      // Forward sweep down, backward up, exact coarse solve: V = V^T.
      EXPECT_NEAR(z1.dot(r2), r1.dot(z2), 1e-12 * z1.norm() * r2.norm()) << threads << " blocks";
      EXPECT_GT(z1.dot(r1), 0.0) << threads << " blocks";
    }
  }
}

TEST(AmgCycle, TwoGridContractionIsIndependentOfTheGridSize) {
  // Two-grid V(1,1) with Gauss-Seidel on 1D Poisson: the factor is a constant well
  // below 1/2 (smoothing factor 1/2 per sweep on the high half of the spectrum, the
  // coarse grid removes the low half). Block Jacobi between 3 blocks with the l1
  // diagonal changes only the block edges: measured 0.21 / 0.20.
  for (int m : {31, 255}) {
    const TwoGrid grid(m);
    AmgCycle serial = grid.cycle(1);
    AmgCycle blocks = grid.cycle(3);
    const double rho1 = contraction(serial, grid.a, 8, 11);
    const double rho3 = contraction(blocks, grid.a, 8, 11);
    EXPECT_LT(rho1, 0.25) << m;  // measured 0.22 (m = 31), 0.20 (m = 255)
    EXPECT_LT(rho3, 0.3) << m;
  }
}

TEST(AmgCycle, ScalesTheInputAndTheOutputElementwise) {
  const TwoGrid grid(20);
  AmgCycle cycle = grid.cycle(2);
  const int n = static_cast<int>(grid.a.rows());
  Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0), s_in(n), s_out(n);
  for (int i = 0; i < n; ++i) {
    s_in[i] = 1.0 + 0.1 * i;
    s_out[i] = 2.0 - 0.01 * i;
  }
  Eigen::VectorXd z(n);
  cycle.apply(r.data(), z.data(), s_in.data(), s_out.data());
  const Eigen::VectorXd expected = s_out.cwiseProduct(apply(cycle, s_in.cwiseProduct(r)));
  EXPECT_LT((z - expected).norm(), 1e-14 * expected.norm());
}

TEST(AmgCycle, ALargeCoarsestLevelIsSweptSymmetrically) {
  // Coarsening stalls on a strongly diagonally dominant matrix (small gamma): the
  // coarsest level is then too large for a dense factor and symmetric sweeps stand in
  // for its solve. Here a single level of 5000 rows, A = tridiag(-1, 3, -1): the cycle
  // must stay symmetric positive definite and contract (Jacobi-like rate 2/3 per
  // sweep, eight sweeps: measured 0.004 in one block, 0.026 in two).
  const int n = 5000;
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) {
    t.emplace_back(i, i, 3.0);
    if (i > 0) t.emplace_back(i, i - 1, -1.0);
    if (i + 1 < n) t.emplace_back(i, i + 1, -1.0);
  }
  RowMatrix a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  for (int threads : {1, 2}) {
    AmgCycle cycle({to_csr(a)}, {}, threads, 1);
    std::mt19937 gen(8);
    std::normal_distribution<double> g;
    Eigen::VectorXd r1(n), r2(n);
    for (auto& v : r1) v = g(gen);
    for (auto& v : r2) v = g(gen);
    const Eigen::VectorXd z1 = apply(cycle, r1), z2 = apply(cycle, r2);
    EXPECT_NEAR(z1.dot(r2), r1.dot(z2), 1e-12 * z1.norm() * r2.norm()) << threads << " blocks";
    EXPECT_GT(z1.dot(r1), 0.0);
    EXPECT_LT(contraction(cycle, a, 4, 3), 0.05) << threads << " blocks";
  }
}

TEST(AmgCycle, RefusesAnInconsistentHierarchy) {
  const TwoGrid grid(10);
  // A zero diagonal cannot be smoothed.
  RowMatrix singular = grid.a;
  singular.coeffRef(4, 4) = 0.0;
  EXPECT_THROW(AmgCycle({to_csr(singular), to_csr(grid.ac)}, {to_csr(grid.p)}, 1, 1), std::invalid_argument);
  // P must map the coarse level onto the fine one.
  RowMatrix short_p = grid.p.topRows(grid.p.rows() - 1);
  EXPECT_THROW(AmgCycle({to_csr(grid.a), to_csr(grid.ac)}, {to_csr(short_p)}, 1, 1), std::invalid_argument);
  // One interpolation per pair of levels.
  EXPECT_THROW(AmgCycle({to_csr(grid.a), to_csr(grid.ac)}, {}, 1, 1), std::invalid_argument);
  // An indefinite coarsest operator has no Cholesky factor.
  RowMatrix indefinite = -grid.ac;
  EXPECT_THROW(AmgCycle({to_csr(grid.a), to_csr(indefinite)}, {to_csr(grid.p)}, 1, 1), std::invalid_argument);
}

namespace {
// L = W^{-1} K: K the 5-point graph Laplacian of a side x side lattice (Neumann), W a
// random diagonal (several materials' m c): J is not symmetric, W J is.
struct WeightedLattice {
  int n;
  std::vector<double> weights;
  SparseMatrixCsc l, a;  // a = I - gamma L, the Newton matrix in T
  WeightedLattice(int side, double gamma, unsigned seed) : n(side * side), weights(n) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> w(0.5, 2.0);
    for (double& x : weights) x = w(gen);
    std::vector<Eigen::Triplet<double>> t;
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const int i = y * side + x;
        int degree = 0;
        auto link = [&](int xx, int yy) {
          if (xx < 0 || yy < 0 || xx >= side || yy >= side) return;
          t.emplace_back(i, yy * side + xx, 1.0 / weights[i]);
          ++degree;
        };
        link(x - 1, y);
        link(x + 1, y);
        link(x, y - 1);
        link(x, y + 1);
        t.emplace_back(i, i, -static_cast<double>(degree) / weights[i]);
      }
    l.resize(n, n);
    l.setFromTriplets(t.begin(), t.end());
    l.makeCompressed();
    SparseMatrixCsc identity(n, n);
    identity.setIdentity();
    a = identity - gamma * l;
  }
};

Eigen::VectorXd apply(AmgPreconditioner& amg, const Eigen::VectorXd& r, const double* in, const double* out) {
  Eigen::VectorXd z(r.size());
  amg.apply(r.data(), z.data(), in, out);
  return z;
}
}  // namespace

TEST(AmgPreconditioner, BoomerAmgHierarchyOnOurThreadsIsSymmetricAndContracts) {
  // 150 x 150 = 22 500 unknowns, above the threaded-cycle size, so the finest level's
  // smoother runs in one block per thread; gamma max|L_jj| up to 8e4: the stiff regime
  // AMG is built for. Random weights W: a w_i / w_j mix-up in building B = W (I - gamma
  // L) from the CSC of L would show as lost contraction.
  const double gamma = 1e4;
  const WeightedLattice lattice(150, gamma, 5);
  const int n = lattice.n;
  AmgPreconditioner amg(2);
  amg.setup(lattice.l, lattice.weights, gamma);

  std::mt19937 gen(5);
  std::normal_distribution<double> g;
  Eigen::VectorXd r1(n), r2(n);
  for (auto& v : r1) v = g(gen);
  for (auto& v : r2) v = g(gen);
  // The cycle V ~ B^{-1} itself (no scales) is symmetric positive definite.
  const Eigen::VectorXd z1 = apply(amg, r1, nullptr, nullptr), z2 = apply(amg, r2, nullptr, nullptr);
  EXPECT_NEAR(z1.dot(r2), r1.dot(z2), 1e-12 * z1.norm() * r2.norm()) << omp_get_max_threads() << " threads";
  EXPECT_GT(z1.dot(r1), 0.0);

  // Stationary iteration on the Newton matrix in T, e <- e - V W A e (A^{-1} = B^{-1} W):
  // BoomerAMG V(1,1) on a 2D Laplacian-like M-matrix contracts by 0.1-0.3 per cycle.
  Eigen::VectorXd e = r1;
  double worst = 0.0;
  for (int k = 0; k < 6; ++k) {
    const double before = e.norm();
    e += apply(amg, -(lattice.a * e), lattice.weights.data(), nullptr);
    worst = std::max(worst, e.norm() / before);
  }
  EXPECT_LT(worst, 0.3);  // measured 0.181 on 1 and 2 threads (random W)
  EXPECT_EQ(amg.stats().setups, 1);
  EXPECT_EQ(amg.stats().applications, 8);
}

TEST(AmgPreconditioner, ARebuildOnRecycledStorageEqualsAFreshBuild) {
  // Each build refills the previous hierarchy's fine-matrix arrays (reordered by the
  // smoother's block split): the result must not depend on that history.
  const WeightedLattice lattice(150, 1.0, 9);
  AmgPreconditioner recycled(2), fresh(2);
  recycled.setup(lattice.l, lattice.weights, 1e4);
  recycled.setup(lattice.l, lattice.weights, 3e4);
  recycled.setup(lattice.l, lattice.weights, 1e4);
  fresh.setup(lattice.l, lattice.weights, 1e4);
  Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(lattice.n, -1.0, 1.0);
  const Eigen::VectorXd a = apply(recycled, r, lattice.weights.data(), nullptr);
  const Eigen::VectorXd b = apply(fresh, r, lattice.weights.data(), nullptr);
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
}

namespace {
// Largest error reduction per cycle over 6 stationary steps e <- e - V W A e on the
// Newton matrix A = I - gamma L (as the test above).
double stationary_contraction(AmgPreconditioner& amg, const WeightedLattice& lattice, const SparseMatrixCsc& a) {
  std::mt19937 gen(17);
  std::normal_distribution<double> g;
  Eigen::VectorXd e(lattice.n);
  for (auto& v : e) v = g(gen);
  double worst = 0.0;
  for (int k = 0; k < 6; ++k) {
    const double before = e.norm();
    e += apply(amg, -(a * e), lattice.weights.data(), nullptr);
    worst = std::max(worst, e.norm() / before);
  }
  return worst;
}
}  // namespace

TEST(AmgPreconditioner, RetargetRunsTheExactCoarseOperatorsOfTheNewGamma) {
  // B(gamma) = W - gamma K is linear in gamma, so with the interpolations kept every
  // Galerkin operator is W_l - gamma K_l. Retargeting to the build's own gamma gives
  // the build's cycle back; to another gamma, the cycle of B(gamma) with the build's P.
  const double gamma = 1e4;
  const WeightedLattice lattice(150, gamma, 5);
  Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(lattice.n, -1.0, 1.0);
  AmgPreconditioner built(2), moved(2);
  built.setup(lattice.l, lattice.weights, gamma);
  moved.setup(lattice.l, lattice.weights, gamma);
  moved.retarget(lattice.l, lattice.weights, 37.0 * gamma);
  moved.retarget(lattice.l, lattice.weights, gamma);
  EXPECT_EQ(moved.gamma(), gamma);
  EXPECT_EQ(moved.built_gamma(), gamma);
  EXPECT_EQ(moved.stats().retargets, 2);
  const Eigen::VectorXd a = apply(built, r, lattice.weights.data(), nullptr);
  const Eigen::VectorXd b = apply(moved, r, lattice.weights.data(), nullptr);
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-10 * a.cwiseAbs().maxCoeff());

  // Interpolations built for a 100x stiffer matrix, the operators retargeted to
  // gamma: the cycle contracts as well as one built at gamma itself (measured 0.181
  // built at gamma, 0.180 retargeted from 100 gamma). Kept without retargeting, the
  // stiffer build's operators over-damp: the cycle for 100 gamma on the matrix at
  // gamma hardly contracts (measured 0.991).
  AmgPreconditioner stiff(2), stale(2);
  stiff.setup(lattice.l, lattice.weights, 100.0 * gamma);
  stale.setup(lattice.l, lattice.weights, 100.0 * gamma);
  stiff.retarget(lattice.l, lattice.weights, gamma);
  const double fresh_rate = stationary_contraction(built, lattice, lattice.a);
  const double retargeted_rate = stationary_contraction(stiff, lattice, lattice.a);
  const double stale_rate = stationary_contraction(stale, lattice, lattice.a);
  std::printf("contraction: built at gamma %.3f, retargeted from 100 gamma %.3f, stale %.3f\n", fresh_rate,
              retargeted_rate, stale_rate);
  EXPECT_LT(fresh_rate, 0.3);
  EXPECT_LT(retargeted_rate, 0.3);
  EXPECT_GT(stale_rate, 0.5);
  EXPECT_EQ(stiff.stats().setups, 1);
}
