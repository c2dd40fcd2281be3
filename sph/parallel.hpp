#pragma once
// When to parallelise a loop. A streaming O(N) loop (a kick, a drift, a min over
// particles) costs ~1-10 ns per particle, a local per-particle update (the stress
// update, the force pass's per-row stress terms) a few tens. What a fork costs
// depends on how the threads wait between tasks (sph/runtime_defaults.hpp; since
// session 22 the team of sph/thread_team.hpp, whose spinning fork makes no system call:
// the figures below are GNU OpenMP's, from before it):
// - sleeping (OMP_WAIT_POLICY=passive): ~20 us per fork on these VMs (15-45 us on the
//   Xeon VM of 2026-12-15, bench/), and a vCPU that slept comes back with its caches
//   cold. Streaming loops run in parallel above 50 000 particles, local updates above
//   20 000.
// - spinning (GOMP_SPINCOUNT, active, or GNU OpenMP's default): a few us (a parallel
//   loop of 19 200 updates took 10.4 us on 2 spinning threads, 25.4 us on 2 passive
//   ones, 16.2 us on one thread, Xeon VM), and a thread that keeps the same rows in every pass keeps them in its own
//   cache: bar_wall (4800, 2 threads, spinning, Xeon VM) 5.82-5.92 s with both thresholds at 1000 against 6.38-6.49 s
//   with the sleeping ones, alternated, the same results bit for bit. (On the session-6 EPYC, OMP_WAIT_POLICY=active,
//   the stress update alone at 4800 particles took 21 ns per particle on 2 threads against 17 on one: the whole run is
//   what was measured here, not each loop.)
// Every loop under these thresholds is elementwise or an exact reduction (min, a sum
// of zeros), so where it runs changes no result.
#include "sph/runtime_defaults.hpp"

namespace thermosph {

struct ParallelThresholds {
  int streaming;     ///< particles above which a streaming loop forks
  int local_update;  ///< particles above which a local update forks
};

/// The thresholds for how this process's threads wait (read once).
inline const ParallelThresholds& parallel_thresholds() {
  static const ParallelThresholds t =
      threads_spin_while_waiting() ? ParallelThresholds{1000, 1000} : ParallelThresholds{50000, 20000};
  return t;
}
inline int streaming_parallel_min() { return parallel_thresholds().streaming; }
inline int local_update_parallel_min() { return parallel_thresholds().local_update; }

}  // namespace thermosph
