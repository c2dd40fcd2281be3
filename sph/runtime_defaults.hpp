#pragma once
// Process-level runtime settings that must be in the environment before the process
// starts (GNU OpenMP and glibc read them at load time). Unless the user chose them,
// restart the program once (execv of /proc/self/exe, same arguments) with
//   OMP_WAIT_POLICY=passive       spinning waits make 2 threads slower than 1 on a busy
//                                 2-core machine (bar_wall: 12-24 s against 5.7-6.2 s
//                                 with one other busy process; README, Threads and load)
//   GLIBC_TUNABLES=glibc.malloc.hugetlb=1
//                                 malloc asks for transparent huge pages (madvise): the
//                                 first touch of a large run's memory and its TLB misses
//                                 cost less (heat_plate at 1M particles: 49.9 / 46.0 s
//                                 against 57.0 / 60-61 s, the same result bit for bit)
// Settings the user made (either variable, or GOMP_SPINCOUNT) are kept as they are.
namespace thermosph {

/// Returns only if no restart was needed or the restart failed (then the run goes on
/// with the settings it has).
void apply_runtime_defaults(char** argv);

}  // namespace thermosph
