// Cell-list CSR neighbour search against brute force (random and lattice sets, 1/2/3D),
// and the space-filling-curve reordering is a permutation that keeps neighbours close.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "sph/neighbour_list.hpp"
#include "sph/pair_kernel.hpp"

using namespace thermosph;

namespace {

template <int D>
Array<Vec<D>> random_points(int n, double box, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0.0, box);
  Array<Vec<D>> x(n);
  for (auto& p : x)
    for (int a = 0; a < D; ++a) p[a] = u(gen);
  return x;
}

template <int D>
Array<Vec<D>> lattice_points(int per_axis, double dx) {
  Array<Vec<D>> x;
  int total = 1;
  for (int a = 0; a < D; ++a) total *= per_axis;
  for (int i = 0; i < total; ++i) {
    Vec<D> p;
    int rest = i;
    for (int a = 0; a < D; ++a) {
      p[a] = (rest % per_axis) * dx;
      rest /= per_axis;
    }
    x.push_back(p);
  }
  return x;
}

void expect_same_lists(const NeighbourList& a, const NeighbourList& b) {
  ASSERT_EQ(a.rows(), b.rows());
  for (int j = 0; j < a.rows(); ++j) {
    std::vector<int> la(a.neighbours.begin() + a.begin(j), a.neighbours.begin() + a.end(j));
    std::vector<int> lb(b.neighbours.begin() + b.begin(j), b.neighbours.begin() + b.end(j));
    std::sort(la.begin(), la.end());
    std::sort(lb.begin(), lb.end());
    ASSERT_EQ(la, lb) << "row " << j;
  }
}

template <int D>
void check_random(int n, double box, double radius, int rows) {
  const auto x = random_points<D>(n, box, 42 + D);
  NeighbourList fast, slow;
  build_neighbour_list<D>(x, rows, radius, fast);
  build_neighbour_list_brute_force<D>(x, rows, radius, slow);
  expect_same_lists(fast, slow);
  EXPECT_GT(fast.entries(), 0u);
}

}  // namespace

TEST(NeighbourSearch, MatchesBruteForceOnRandomPoints1D) { check_random<1>(2000, 1.0, 0.003, 2000); }
TEST(NeighbourSearch, MatchesBruteForceOnRandomPoints2D) { check_random<2>(3000, 1.0, 0.05, 3000); }
TEST(NeighbourSearch, MatchesBruteForceOnRandomPoints3D) { check_random<3>(3000, 1.0, 0.12, 3000); }
TEST(NeighbourSearch, RowsSubsetSeeAllColumns) { check_random<2>(1000, 1.0, 0.08, 400); }

TEST(NeighbourSearch, LatticeCountsAreExact) {
  // Interior point of a unit lattice with radius 1.5 dx: 2 in 1D, 8 in 2D, 18 in 3D
  // (distances 1 and sqrt(2); sqrt(3) = 1.73 > 1.5). Lattice distances equal to the
  // radius never occur, so the strict "<" is unambiguous.
  const double dx = 0.1;
  {
    const auto x = lattice_points<1>(11, dx);
    NeighbourList l;
    build_neighbour_list<1>(x, static_cast<int>(x.size()), 1.5 * dx, l);
    EXPECT_EQ(l.end(5) - l.begin(5), 2);
  }
  {
    const auto x = lattice_points<2>(11, dx);
    NeighbourList l, b;
    build_neighbour_list<2>(x, static_cast<int>(x.size()), 1.5 * dx, l);
    build_neighbour_list_brute_force<2>(x, static_cast<int>(x.size()), 1.5 * dx, b);
    EXPECT_EQ(l.end(60) - l.begin(60), 8);
    expect_same_lists(l, b);
  }
  {
    const auto x = lattice_points<3>(7, dx);
    NeighbourList l, b;
    build_neighbour_list<3>(x, static_cast<int>(x.size()), 1.5 * dx, l);
    build_neighbour_list_brute_force<3>(x, static_cast<int>(x.size()), 1.5 * dx, b);
    EXPECT_EQ(l.end(171) - l.begin(171), 18);  // (3,3,3) in a 7^3 lattice
    expect_same_lists(l, b);
  }
}

TEST(NeighbourSearch, VersionChangesOnEveryBuild) {
  const auto x = random_points<2>(100, 1.0, 7);
  NeighbourList l;
  build_neighbour_list<2>(x, 100, 0.2, l);
  const auto v1 = l.version;
  build_neighbour_list<2>(x, 100, 0.2, l);
  EXPECT_NE(l.version, v1);
}

TEST(NeighbourSearch, IndependentOfThreadCountAndSymmetric) {
  const auto x = random_points<2>(2000, 1.0, 9);
  NeighbourList l, serial;
  build_neighbour_list<2>(x, 2000, 0.05, l);  // all threads
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  build_neighbour_list<2>(x, 2000, 0.05, serial);
  omp_set_num_threads(threads);
  EXPECT_EQ(l.offsets, serial.offsets);  // identical, entry for entry, in the same order
  EXPECT_EQ(l.neighbours, serial.neighbours);
  EXPECT_EQ(l.mirror, serial.mirror);
  std::set<std::pair<int, int>> pairs;
  for (int j = 0; j < l.rows(); ++j)
    for (int e = l.begin(j); e < l.end(j); ++e) pairs.insert({j, l.neighbours[e]});
  for (const auto& [j, k] : pairs) ASSERT_TRUE(pairs.count({k, j})) << j << " " << k;
}

TEST(SpaceFillingCurve, IsAPermutationThatImprovesLocality) {
  auto x = random_points<2>(5000, 1.0, 11);
  const auto perm = space_filling_curve_order<2>(x, 5000, 0.02);
  std::vector<int> sorted = perm;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> iota(5000);
  std::iota(iota.begin(), iota.end(), 0);
  ASSERT_EQ(sorted, iota);
  // Mean |j - k| over neighbour pairs (memory distance) must drop substantially.
  auto mean_gap = [](const Array<Vec<2>>& pts) {
    NeighbourList l;
    build_neighbour_list<2>(pts, static_cast<int>(pts.size()), 0.03, l);
    double gap = 0;
    for (int j = 0; j < l.rows(); ++j)
      for (int e = l.begin(j); e < l.end(j); ++e) gap += std::abs(j - l.neighbours[e]);
    return gap / static_cast<double>(l.entries());
  };
  Array<Vec<2>> reordered(5000);
  for (int i = 0; i < 5000; ++i) reordered[i] = x[perm[i]];
  EXPECT_LT(mean_gap(reordered), 0.1 * mean_gap(x));
}

// The half-list pair passes walk PairKernel::active only: it must hold exactly the upper
// entries within the kernel's support (|r_jk| < support hbar_jk), in list order, for every
// kernel, with unequal h and a search radius with a skin beyond the support.
TEST(PairKernel, SupportedEntriesAreExactlyTheUpperEntriesInsideTheSupport) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 1500;
  Array<Vec<2>> x(n);
  std::vector<double> h(n);
  for (int i = 0; i < n; ++i) {
    x[i] = Vec<2>(u(rng), u(rng));
    h[i] = 0.01 * (1.0 + 0.3 * u(rng));
  }
  NeighbourList list;
  build_neighbour_list<2>(x, n, 2.0 * 0.013 * 1.2, list);  // support 2 h_max, skin 20%
  for (KernelKind kind : {KernelKind::CubicSpline, KernelKind::QuadraticSpline, KernelKind::Gaussian,
                          KernelKind::SuperGaussian, KernelKind::WendlandC2, KernelKind::WendlandC4}) {
    PairKernel<2> kernel;
    evaluate_pair_kernel<2>(kind, x, h, list, kernel);
    long skipped = 0;
    for (int j = 0; j < n; ++j) {
      std::vector<int> expected;
      for (int e = list.upper[j]; e < list.end(j); ++e) {
        const int k = list.neighbours[e];
        if ((x[j] - x[k]).norm() < kernel.support * 0.5 * (h[j] + h[k])) expected.push_back(e);
      }
      const std::vector<int> got(kernel.active.begin() + list.upper[j], kernel.active.begin() + kernel.active_end[j]);
      ASSERT_EQ(got, expected) << "row " << j << " kernel " << static_cast<int>(kind);
      skipped += (list.end(j) - list.upper[j]) - static_cast<long>(got.size());
    }
    EXPECT_GT(skipped, 0);  // the skin's entries exist, and are left out
  }
}
