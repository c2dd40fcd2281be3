#pragma once
// Process-level runtime settings that must be in the environment before the process
// starts (GNU OpenMP and glibc read them at load time). Unless the user chose them,
// restart the program once (execv of /proc/self/exe, same arguments) with
//   the wait policy (choose_wait_policy): THERMOSPH_TEAM_SPIN=200 (the per-step team's
//                                 idle threads spin 200 us, sph/thread_team.hpp) if every
//                                 thread has a core of its own at start, else 0; and
//                                 OMP_WAIT_POLICY=passive for GNU OpenMP's threads either way
//   GLIBC_TUNABLES=glibc.malloc.hugetlb=1:glibc.malloc.top_pad=67108864:glibc.malloc.arena_max=1
//                                 malloc asks for transparent huge pages (madvise): the
//                                 first touch of a large run's memory and its TLB misses
//                                 cost less (heat_plate at 1M particles: 49.9 / 46.0 s
//                                 against 57.0 / 60-61 s, the same result bit for bit).
//                                 A first touch of a 4 KB page costs 8.2-8.6 us on these
//                                 VMs (12 MB mapped and touched, 3 rounds), 0.11-0.16 us
//                                 per 4 KB in huge pages. top_pad: the heap grows 64 MB
//                                 at a time (address space, not memory), so huge pages
//                                 cover a small run's arrays too, and what it frees stays
//                                 with malloc for the next arrays. arena_max=1: the
//                                 team's workers allocate from that heap, not from an
//                                 arena of their own in 4 KB pages (a worker's first task,
//                                 its part of a neighbour list, took 3.4 ms against the
//                                 caller's 0.23). two_bars' 5 us window (2 threads): the
//                                 set-up before the first step 3.6-8.4 ms in 14 runs ->
//                                 1.6-3.7 ms in 64 (medians 1.7-2.1).
//   OPENBLAS_THREAD_TIMEOUT=22    OpenBLAS's idle threads sleep after 2^22 cycles, not
//                                 2^28: its pool no longer spins through the first
//                                 0.1-0.2 s of every run on the OpenMP threads' cores
// Settings the user made (THERMOSPH_TEAM_SPIN, OMP_WAIT_POLICY, GOMP_SPINCOUNT,
// OPENBLAS_THREAD_TIMEOUT, GLIBC_TUNABLES) are kept.
// The choice and why are in THERMOSPH_WAIT_POLICY (wait_policy_report()) for the plan
// print and summary.json.
#include <string>

namespace thermosph {

/// Returns only if no restart was needed or the restart failed (then the run goes on
/// with the settings it has).
void apply_runtime_defaults(char** argv);

/// How the per-step threads wait between tasks, for a run of `threads`
/// threads on `cores` cores while `others_running` other tasks are runnable.
/// Measured on a 2-vCPU Xeon VM (bar_wall, 4800 particles, 2 threads, 2026-12-15):
/// idle machine, passive 7.0-7.6 s against spinning 5.8-6.0 s (a sleeping vCPU
/// wakes in 15-45 us and with its caches cold); one other busy process, passive
/// 7.9 s against spinning 15.7 s (a spinning thread takes the core the working one
/// needs). So: spin when each thread has a free core, else sleep at once. (Those were
/// GNU OpenMP's threads; since session 22 the per-step passes run on the team, whose
/// threads follow the same choice.)
struct WaitPolicy {
  bool spin = false;
  std::string variable, value;  ///< the environment setting that makes it
};
WaitPolicy choose_wait_policy(int others_running, int threads, int cores);

/// What the run's threads do while they wait, and why (the restart's note), e.g.
/// "spin (THERMOSPH_TEAM_SPIN=200 us, OMP_WAIT_POLICY=passive): 0 other running tasks at
/// start, 2 threads, 2 cores".
std::string wait_policy_report();

/// True when the threads of the per-step passes spin while they wait:
/// THERMOSPH_TEAM_SPIN above zero where it is set (the team, sph/thread_team.hpp);
/// otherwise as GNU OpenMP's threads would: OMP_WAIT_POLICY active, GOMP_SPINCOUNT above
/// zero, or neither set (GNU OpenMP's own default spins).
bool threads_spin_while_waiting();

/// How long the team's idle workers spin before they sleep (microseconds):
/// THERMOSPH_TEAM_SPIN where set, else 200 if threads_spin_while_waiting(), else 0.
double team_spin_microseconds();

}  // namespace thermosph
