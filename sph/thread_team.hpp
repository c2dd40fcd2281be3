#pragma once
// A fork-join team for the passes of an explicit time step, in place of one OpenMP
// parallel region per pass.
//
// Why: GNU OpenMP makes two system calls per parallel region even while its threads
// spin (a futex wake when the team is released, another at the closing barrier:
// strace of a loop of empty regions, 2 futex calls per region), and on these VMs a
// system call costs about 1 us (getppid, futex wake: 0.96-0.99 us). An empty region took
// 2.8-3.3 us on 2 threads, a drift-sized loop of 4800 particles 4.7-5.6 us against
// 1.2 us serial; bar_wall's step (4800 particles, 2 threads, 437 us) forked 13 regions,
// 26 futex calls per step. The cross-core round trip itself is 0.36-0.50 us here.
//
// This team's workers are started once and wait for work on a generation counter:
// spinning (a pause per poll, no system call) for up to spin_limit after their last
// task, then asleep in a futex wait (std::atomic::wait); the caller wakes sleepers with
// a system call only when there are any. The caller runs part 0 of each task itself
// and waits for the workers' parts the same way (spinning, then asleep). Where the threads spin is the runtime
// policy's choice (sph/runtime_defaults.hpp: spin only if each thread has a core; else
// the workers sleep at once, as OMP_WAIT_POLICY=passive).
//
// Rules for a task: it must not use OpenMP's parallel constructs or thread numbers (the
// workers are not OpenMP threads; omp simd is fine); an exception thrown in any part is
// rethrown by run() on the caller after every part has ended; a run() from inside a task
// runs inline, as a team of one.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace thermosph {

class ThreadTeam {
 public:
  /// The process's team, of omp_get_max_threads() threads (rebuilt when that changes).
  /// One caller thread at a time (the run's own thread, and the team's tasks themselves).
  static ThreadTeam& get();

  int size() const { return size_; }

  /// task(t, size) for t = 0..size-1, t = 0 on the caller; returns when all have ended.
  template <class Task>
  void run(Task&& task) {
    if (size_ == 1 || inside_task()) {
      task(0, 1);
      return;
    }
    using T = std::remove_reference_t<Task>;
    dispatch([](void* context, int t, int team) { (*static_cast<T*>(context))(t, team); }, static_cast<void*>(&task));
  }

  /// Thread t's rows of [0, n) split over `team` threads in order: the partition every
  /// pass uses (RowAccumulator::block_of too), so a thread keeps the same rows in its cache.
  static std::pair<int, int> block(int n, int t, int team) {
    const long long r = n;
    return {static_cast<int>(r * t / team), static_cast<int>(r * (t + 1) / team)};
  }

  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;
  ~ThreadTeam();

 private:
  using Trampoline = void (*)(void*, int, int);
  ThreadTeam(int size, std::chrono::microseconds spin_limit);
  void dispatch(Trampoline fn, void* context);
  void work(int t);
  /// Wait until ready(word): spinning up to `limit`, then in a futex wait counted in
  /// `sleepers` (whoever changes `word` wakes it when the count is above zero).
  template <class T, class Ready>
  static void spin_then_sleep(std::atomic<T>& word, std::atomic<int>& sleepers, std::chrono::microseconds limit,
                              Ready ready);
  static bool& inside_task();

  int size_;
  std::chrono::microseconds spin_limit_;
  std::vector<std::thread> workers_;
  alignas(64) std::atomic<unsigned> generation_{0};
  alignas(64) std::atomic<int> done_{0};
  alignas(64) std::atomic<int> sleepers_{0};
  std::atomic<int> caller_sleepers_{0};
  Trampoline fn_ = nullptr;
  void* context_ = nullptr;
  bool stop_ = false;
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

/// body(begin, end) over [0, n): on the team in its blocks when n > threshold, else on
/// the caller as one block.
template <class Body>
void parallel_blocks(int n, int threshold, Body&& body) {
  ThreadTeam& team = ThreadTeam::get();
  if (n <= threshold || team.size() == 1) {
    body(0, n);
    return;
  }
  team.run([&](int t, int size) {
    const auto [begin, end] = ThreadTeam::block(n, t, size);
    body(begin, end);
  });
}

/// block_value(begin, end) over the blocks of [0, n) (as parallel_blocks), combined in
/// block order by combine(a, b). For a combine whose result does not depend on the
/// partition (min, max, an integer sum), the result is the same on any thread count.
template <class T, class BlockValue, class Combine>
T parallel_reduce(int n, int threshold, BlockValue&& block_value, Combine&& combine) {
  ThreadTeam& team = ThreadTeam::get();
  if (n <= threshold || team.size() == 1) return block_value(0, n);
  struct alignas(64) Slot {
    T value;
  };
  thread_local std::vector<Slot> caller_parts;  // no allocation per call
  // A reference: inside the task, the name caller_parts would be each worker's own.
  std::vector<Slot>& parts = caller_parts;
  parts.resize(team.size());
  team.run([&](int t, int size) {
    const auto [begin, end] = ThreadTeam::block(n, t, size);
    parts[t].value = block_value(begin, end);
  });
  T result = parts[0].value;
  for (int t = 1; t < team.size(); ++t) result = combine(result, parts[t].value);
  return result;
}

/// The least of block_min(begin, end) over the blocks of [0, n).
template <class BlockMin>
double parallel_min(int n, int threshold, BlockMin&& block_min) {
  return parallel_reduce<double>(n, threshold, block_min, [](double a, double b) { return std::min(a, b); });
}

/// Sums of K row terms over [0, n), added in an order fixed by n alone (the same on any
/// thread count): terms(j, sums) adds row j's K terms into sums; the rows go in chunks of
/// 256, four interleaved partial sums in each (so the loop can run several rows at once),
/// and the chunks' sums are added in chunk order on the caller. On the team (above
/// `threshold` rows) in blocks of whole chunks, so each thread reads about the rows it
/// holds: a per-step serial sum on the caller pulled the worker's rows into the caller's
/// cache as shared lines, and the worker's next store to them waited on the invalidations.
template <int K, class Terms>
std::array<double, K> fixed_order_sums(int n, int threshold, Terms&& terms) {
  constexpr int chunk = 256;
  const int chunks = (n + chunk - 1) / chunk;
  thread_local std::vector<std::array<double, K>> caller_parts;  // no allocation per call
  std::vector<std::array<double, K>>& parts = caller_parts;      // (the caller's, in the task)
  parts.resize(chunks);
  parallel_blocks(chunks, threshold / chunk, [&](int first, int last) {
    for (int c = first; c < last; ++c) {
      double lane[4][K] = {};
      const int begin = c * chunk, end = std::min(n, begin + chunk);
      int j = begin;
      for (; j + 4 <= end; j += 4)
        for (int l = 0; l < 4; ++l) terms(j + l, lane[l]);
      for (; j < end; ++j) terms(j, lane[0]);
      for (int k = 0; k < K; ++k) parts[c][k] = (lane[0][k] + lane[1][k]) + (lane[2][k] + lane[3][k]);
    }
  });
  std::array<double, K> total{};
  for (int c = 0; c < chunks; ++c)
    for (int k = 0; k < K; ++k) total[k] += parts[c][k];
  return total;
}

}  // namespace thermosph
