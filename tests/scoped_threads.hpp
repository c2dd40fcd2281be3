#pragma once
// Sets the OpenMP thread count (which sizes the thread team, sph/thread_team.hpp) for one scope.
#include <omp.h>

namespace thermosph::testing {

class ScopedThreads {
 public:
  explicit ScopedThreads(int n) : old_(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~ScopedThreads() { omp_set_num_threads(old_); }
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;

 private:
  int old_;
};

}  // namespace thermosph::testing
