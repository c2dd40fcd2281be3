#pragma once
// When to parallelise a loop. A streaming O(N) loop (a kick, a drift, a min over
// particles) costs ~1-10 ns per particle; an OpenMP fork/join with the passive wait
// policy costs ~20 us on these VMs (bench/), more than the whole loop below a few
// tens of thousands of particles. Such loops run in parallel only above this size.
namespace thermosph {
inline constexpr int streaming_parallel_min = 50000;
// A local per-particle update of a few tens of ns (the stress update, the force pass's
// per-row stress terms) still loses to the fork below ~10^4 particles: at 4800
// particles on 2 threads the stress update took 21 ns per particle against 17 on one
// (bench/mechanics_passes, OMP_WAIT_POLICY=active).
inline constexpr int local_update_parallel_min = 20000;
}  // namespace thermosph
