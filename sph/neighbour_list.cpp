#include "sph/neighbour_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "sph/thread_team.hpp"

namespace thermosph {

namespace {

template <int D>
struct CellGrid {
  Vec<D> origin;
  std::array<int, D> dims{};
  double cell = 1.0;
  std::vector<int> cell_start;  // size ncells+1
  std::vector<int> sorted;      // particle indices grouped by cell

  int cell_coord(double x, int axis) const {
    int c = static_cast<int>(std::floor((x - origin[axis]) / cell));
    return std::clamp(c, 0, dims[axis] - 1);
  }
  int linear(const std::array<int, D>& c) const {
    int id = 0;
    for (int a = D - 1; a >= 0; --a) id = id * dims[a] + c[a];
    return id;
  }
  std::array<int, D> coords(const Vec<D>& x) const {
    std::array<int, D> c{};
    for (int a = 0; a < D; ++a) c[a] = cell_coord(x[a], a);
    return c;
  }

  void build(const Array<Vec<D>>& x, double radius) {
    const int n = static_cast<int>(x.size());
    Vec<D> lo = Vec<D>::Constant(0.0), hi = Vec<D>::Constant(0.0);
    if (n > 0) {
      lo = x[0];
      hi = x[0];
    }
    for (int i = 1; i < n; ++i) {
      lo = lo.cwiseMin(x[i]);
      hi = hi.cwiseMax(x[i]);
    }
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < D; ++a)
        if (!std::isfinite(x[i][a])) throw std::runtime_error("non-finite particle position in neighbour search");
    cell = radius;
    origin = lo;
    long total = 1;
    for (int a = 0; a < D; ++a) {
      dims[a] = std::max(1, static_cast<int>(std::floor((hi[a] - lo[a]) / cell)) + 1);
      total *= dims[a];
    }
    if (total > 200'000'000L)
      throw std::runtime_error("neighbour grid too large: particles spread too far for the search radius");
    cell_start.assign(total + 1, 0);
    std::vector<int> cell_of(n);
    for (int i = 0; i < n; ++i) {
      cell_of[i] = linear(coords(x[i]));
      ++cell_start[cell_of[i] + 1];
    }
    for (long c = 0; c < total; ++c) cell_start[c + 1] += cell_start[c];
    sorted.resize(n);
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    for (int i = 0; i < n; ++i) sorted[fill[cell_of[i]]++] = i;  // stable: index order within a cell
  }

  // Visit each candidate index in the 3^D block around x, cells in fixed order.
  template <class F>
  void for_each_candidate(const Vec<D>& x, F&& f) const {
    const auto c = coords(x);
    std::array<int, D> lo{}, hi{};
    for (int a = 0; a < D; ++a) {
      lo[a] = std::max(0, c[a] - 1);
      hi[a] = std::min(dims[a] - 1, c[a] + 1);
    }
    if constexpr (D == 1) {
      for (int i = lo[0]; i <= hi[0]; ++i) visit_cell(linear({i}), f);
    } else if constexpr (D == 2) {
      for (int jy = lo[1]; jy <= hi[1]; ++jy)
        for (int ix = lo[0]; ix <= hi[0]; ++ix) visit_cell(linear({ix, jy}), f);
    } else {
      for (int kz = lo[2]; kz <= hi[2]; ++kz)
        for (int jy = lo[1]; jy <= hi[1]; ++jy)
          for (int ix = lo[0]; ix <= hi[0]; ++ix) visit_cell(linear({ix, jy, kz}), f);
    }
  }
  template <class F>
  void visit_cell(int id, F& f) const {
    for (int s = cell_start[id]; s < cell_start[id + 1]; ++s) f(sorted[s]);
  }
};

}  // namespace

namespace {

// Mirror entries of a symmetric list in one sweep: rows j in ascending order visit their
// upper entries (j, k), k > j; row k's lower entries are the j < k that list it, in the
// same ascending order, so a cursor per row meets (k, j) next. Returns false if the list
// is not symmetric (both builders list |x_j - x_k| < radius, which is: a broken invariant).
bool mirror_by_sweep(NeighbourList& list, std::vector<int>& cursor) {
  const int rows = list.rows();
  cursor.assign(list.offsets.begin(), list.offsets.end() - 1);
  const int* nb = list.neighbours.data();
  int* mirror = list.mirror.data();
  for (int j = 0; j < rows; ++j)
    for (int e = list.upper[j]; e < list.end(j); ++e) {
      const int k = nb[e];
      if (k >= rows) {
        mirror[e] = -1;
        continue;
      }
      const int c = cursor[k];
      if (c >= list.upper[k] || nb[c] != j) return false;
      mirror[e] = c;
      mirror[c] = e;
      cursor[k] = c + 1;
    }
  for (int k = 0; k < rows; ++k)
    if (cursor[k] != list.upper[k]) return false;  // a lower entry nobody listed
  return true;
}

}  // namespace

void index_half_list(NeighbourList& list) {
  const int rows = list.rows();
  list.upper.resize(rows);
  list.mirror.resize(list.entries());
  list.longest_upper = parallel_reduce<int>(
      rows, 0,
      [&](int begin, int end) {
        int longest = 0;
        for (int j = begin; j < end; ++j) {
          const auto first = list.neighbours.begin() + list.begin(j), last = list.neighbours.begin() + list.end(j);
          list.upper[j] = static_cast<int>(std::upper_bound(first, last, j) - list.neighbours.begin());
          longest = std::max(longest, list.end(j) - list.upper[j]);
        }
        return longest;
      },
      [](int a, int b) { return std::max(a, b); });
  if (!mirror_by_sweep(list, list.scratch))
    throw std::logic_error("neighbour list is not symmetric: a pair (j, k) without its (k, j)");
}

template <int D>
void build_neighbour_list(const Array<Vec<D>>& x, int rows, double radius, NeighbourList& out) {
  if (!(radius > 0.0)) throw std::invalid_argument("neighbour search radius must be positive");
  CellGrid<D> grid;
  grid.build(x, radius);
  const double r2 = radius * radius;
  out.offsets.assign(rows + 1, 0);
  ThreadTeam& team = ThreadTeam::get();
  out.thread_rows.resize(team.size());
  // One pass over the candidates: each part lists a fixed block of rows into its own
  // buffer, then the blocks are copied into place. Rows are independent, so the result
  // does not depend on the thread count. On the team, as every per-step pass (GNU
  // OpenMP is passive): bar_wall's reference list took 4.0-5.3 ms as an OpenMP region
  // with its barrier, 2.3-2.5 ms here (0.5-0.7 ms of it the team's start, which its first
  // use pays wherever it is).
  team.run([&](int t, int parts) {
    const auto [lo, hi] = ThreadTeam::block(rows, t, parts);
    std::vector<int>& mine = out.thread_rows[t];  // kept: no fresh pages per rebuild
    mine.clear();
    for (int j = lo; j < hi; ++j) {
      const std::size_t first = mine.size();
      const Vec<D> xj = x[j];
      grid.for_each_candidate(xj, [&](int k) {
        if (k != j && (xj - x[k]).squaredNorm() < r2) mine.push_back(k);
      });
      std::sort(mine.begin() + static_cast<std::ptrdiff_t>(first), mine.end());
      out.offsets[j + 1] = static_cast<int>(mine.size() - first);
    }
  });
  for (int j = 0; j < rows; ++j) out.offsets[j + 1] += out.offsets[j];
  out.neighbours.resize(out.offsets[rows]);
  team.run([&](int t, int parts) {
    const int lo = ThreadTeam::block(rows, t, parts).first;
    const std::vector<int>& mine = out.thread_rows[t];
    std::copy(mine.begin(), mine.end(), out.neighbours.begin() + out.offsets[lo]);
  });
  out.radius = radius;
  index_half_list(out);
  ++out.version;
}

template <int D>
void build_neighbour_list_brute_force(const Array<Vec<D>>& x, int rows, double radius, NeighbourList& out) {
  const int n = static_cast<int>(x.size());
  out.offsets.assign(1, 0);
  out.neighbours.clear();
  for (int j = 0; j < rows; ++j) {
    for (int k = 0; k < n; ++k)
      if (k != j && (x[j] - x[k]).squaredNorm() < radius * radius) out.neighbours.push_back(k);
    out.offsets.push_back(static_cast<int>(out.neighbours.size()));
  }
  out.radius = radius;
  index_half_list(out);
  ++out.version;
}

namespace {
// Interleave the bits of up to three 21-bit cell coordinates.
std::uint64_t morton_key(const int* c, int d) {
  std::uint64_t key = 0;
  for (int bit = 0; bit < 21; ++bit)
    for (int a = 0; a < d; ++a) key |= static_cast<std::uint64_t>((c[a] >> bit) & 1) << (bit * d + a);
  return key;
}
}  // namespace

template <int D>
std::vector<int> space_filling_curve_order(const Array<Vec<D>>& x, int count, double cell) {
  std::vector<int> perm(count);
  std::iota(perm.begin(), perm.end(), 0);
  if (count == 0) return perm;
  Vec<D> lo = x[0];
  for (int i = 1; i < count; ++i) lo = lo.cwiseMin(x[i]);
  std::vector<std::uint64_t> key(count);
  for (int i = 0; i < count; ++i) {
    int c[3] = {0, 0, 0};
    for (int a = 0; a < D; ++a) c[a] = std::clamp(static_cast<int>((x[i][a] - lo[a]) / cell), 0, (1 << 21) - 1);
    key[i] = morton_key(c, D);
  }
  std::stable_sort(perm.begin(), perm.end(), [&](int a, int b) { return key[a] < key[b]; });
  return perm;
}

#define THERMOSPH_INSTANTIATE(D)                                                                        \
  template void build_neighbour_list<D>(const Array<Vec<D>>&, int, double, NeighbourList&);             \
  template void build_neighbour_list_brute_force<D>(const Array<Vec<D>>&, int, double, NeighbourList&); \
  template std::vector<int> space_filling_curve_order<D>(const Array<Vec<D>>&, int, double);
THERMOSPH_INSTANTIATE(1)
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
