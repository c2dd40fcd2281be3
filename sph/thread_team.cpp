#include "sph/thread_team.hpp"

#include <immintrin.h>
#include <omp.h>

#include "sph/runtime_defaults.hpp"

namespace thermosph {

namespace {

// How long an idle worker spins before it sleeps (sph/runtime_defaults.hpp): 0.2 ms where
// each thread has a core (longer than the serial stretches inside a step, shorter than a
// snapshot's output), zero where the threads must not spin (a busy machine).
std::chrono::microseconds spin_limit() {
  return std::chrono::microseconds(static_cast<long long>(team_spin_microseconds()));
}

}  // namespace

bool& ThreadTeam::inside_task() {
  thread_local bool inside = false;
  return inside;
}

ThreadTeam& ThreadTeam::get() {
  static std::unique_ptr<ThreadTeam> team;
  // A task's own call (a worker's, or the caller's part) keeps the team it runs on.
  if (team && inside_task()) return *team;
  const int wanted = std::max(1, omp_get_max_threads());
  if (!team || team->size_ != wanted) {
    team.reset();  // joins the old workers first
    team.reset(new ThreadTeam(wanted, spin_limit()));
  }
  return *team;
}

ThreadTeam::ThreadTeam(int size, std::chrono::microseconds limit) : size_(size), spin_limit_(limit) {
  workers_.reserve(size_ - 1);
  for (int t = 1; t < size_; ++t) workers_.emplace_back([this, t] { work(t); });
}

ThreadTeam::~ThreadTeam() {
  stop_ = true;
  generation_.fetch_add(1, std::memory_order_seq_cst);
  generation_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadTeam::dispatch(Trampoline fn, void* context) {
  fn_ = fn;
  context_ = context;
  done_.store(0, std::memory_order_relaxed);
  // seq_cst pairs with the worker's sleepers increment and re-check: either it sees the
  // new generation, or this sees it asleep and wakes it.
  generation_.fetch_add(1, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) generation_.notify_all();
  inside_task() = true;
  try {
    fn(context, 0, size_);
  } catch (...) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!error_) error_ = std::current_exception();
  }
  inside_task() = false;
  // Wait for the workers' parts as they wait for tasks: spinning up to the spin limit,
  // then asleep (a caller that kept spinning on a busy machine took the core a woken
  // worker needed: the test suite, two processes at once, 50 -> 324 s).
  const auto until = std::chrono::steady_clock::now() + spin_limit_;
  for (int polls = 1; done_.load(std::memory_order_acquire) != size_ - 1; ++polls) {
    if (polls % 256 == 0 && std::chrono::steady_clock::now() >= until) {
      caller_sleeping_.store(true, std::memory_order_seq_cst);
      int done;
      while ((done = done_.load(std::memory_order_seq_cst)) != size_ - 1) done_.wait(done);
      caller_sleeping_.store(false, std::memory_order_relaxed);
      break;
    }
    _mm_pause();
  }
  if (error_) {
    std::exception_ptr e;
    std::swap(e, error_);
    std::rethrow_exception(e);
  }
}

void ThreadTeam::work(int t) {
  inside_task() = true;
  // The generation at the team's construction, not as loaded here: the first task may be
  // dispatched before this thread starts.
  unsigned seen = 0;
  for (;;) {
    unsigned now = generation_.load(std::memory_order_acquire);
    if (now == seen) {
      // Spin, polling the clock every 256 pauses, then sleep until the generation moves.
      const auto until = std::chrono::steady_clock::now() + spin_limit_;
      for (int polls = 1;; ++polls) {
        now = generation_.load(std::memory_order_acquire);
        if (now != seen) break;
        if (polls % 256 == 0 && std::chrono::steady_clock::now() >= until) {
          sleepers_.fetch_add(1, std::memory_order_seq_cst);
          while ((now = generation_.load(std::memory_order_seq_cst)) == seen) generation_.wait(seen);
          sleepers_.fetch_sub(1, std::memory_order_relaxed);
          break;
        }
        _mm_pause();
      }
    }
    seen = now;
    if (stop_) return;
    try {
      fn_(context_, t, size_);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    // seq_cst pairs with the caller's flag and re-check, as the generation's with sleepers_.
    done_.fetch_add(1, std::memory_order_seq_cst);
    if (caller_sleeping_.load(std::memory_order_seq_cst)) done_.notify_all();
  }
}

}  // namespace thermosph
