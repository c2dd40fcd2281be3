#pragma once
// When to parallelise a loop. A streaming O(N) loop (a kick, a drift, a min over
// particles) costs ~1-10 ns per particle; an OpenMP fork/join with the passive wait
// policy costs ~20 us on these VMs (bench/), more than the whole loop below a few
// tens of thousands of particles. Such loops run in parallel only above this size.
namespace thermosph {
inline constexpr int streaming_parallel_min = 50000;
}
