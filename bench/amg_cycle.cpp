// Cost of one AMG setup and one V-cycle on a lattice matrix shaped like the SPH heat
// operator (2D: 21-point stencil, |offset|^2 <= 5; 3D: 27-point cube), by thread
// count: the V-cycle is memory-bound, so this is where its threading and storage
// choices are measured (bench/README.md). Usage: amg_cycle [side] [dimension] [cycles]
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "bench/bench_args.hpp"
#include "thermal/solver/amg_preconditioner.hpp"

using namespace thermosph;

int main(int argc, char** argv) {
  int side = 1000, dimension = 2, cycles = 40;
  try {
    if (argc > 4) throw bench::UsageError("at most three arguments");
    if (argc > 1) side = static_cast<int>(bench::integer_argument("side", argv[1], 2, 100000));
    if (argc > 2) dimension = static_cast<int>(bench::integer_argument("dimension", argv[2], 2, 3));
    if (argc > 3) cycles = static_cast<int>(bench::integer_argument("cycles", argv[3], 1, 1000000));
  } catch (const bench::UsageError& e) {
    std::fprintf(stderr, "amg_cycle: %s\nusage: %s [side=1000] [dimension=2|3] [cycles=40]\n", e.what(), argv[0]);
    return 2;
  }
  const int nz = dimension == 3 ? side : 1;
  const long n = static_cast<long>(side) * side * nz;
  std::vector<Eigen::Triplet<double>> t;
  const int reach = dimension == 3 ? 1 : 2;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const long i = (static_cast<long>(z) * side + y) * side + x;
        double diagonal = 0.0;
        for (int dz = dimension == 3 ? -1 : 0; dz <= (dimension == 3 ? 1 : 0); ++dz)
          for (int dy = -reach; dy <= reach; ++dy)
            for (int dx = -reach; dx <= reach; ++dx) {
              if ((dx | dy | dz) == 0 || dx * dx + dy * dy + dz * dz > 5) continue;
              const int xx = x + dx, yy = y + dy, zz = z + dz;
              if (xx < 0 || yy < 0 || zz < 0 || xx >= side || yy >= side || zz >= nz) continue;
              const double w = 1.0 / (dx * dx + dy * dy + dz * dz);
              t.emplace_back(i, (static_cast<long>(zz) * side + yy) * side + xx, w);
              diagonal -= w;
            }
        t.emplace_back(i, i, diagonal);
      }
  SparseMatrixCsc l(n, n);
  l.setFromTriplets(t.begin(), t.end());
  l.makeCompressed();
  const std::vector<double> weights(n, 1.0);
  std::vector<double> r(n, 1.0), z(n);
  for (long i = 0; i < n; ++i) r[i] = std::sin(0.001 * i);
  AmgPreconditioner amg(dimension);
  for (int build = 0; build < 3; ++build) amg.setup(l, weights, 1e3 * (build + 1));
  amg.apply(r.data(), z.data(), weights.data(), nullptr);
  const auto start = std::chrono::steady_clock::now();
  for (int c = 0; c < cycles; ++c) amg.apply(r.data(), z.data(), weights.data(), nullptr);
  const double cycle_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / cycles;
  std::printf("{\"rows\":%ld,\"nonzeros\":%ld,\"threads\":%d,\"setup_s\":%.4f,\"cycle_ms\":%.3f}\n", n,
              static_cast<long>(l.nonZeros()), omp_get_max_threads(), amg.stats().setup_seconds / 3, 1e3 * cycle_s);
}
