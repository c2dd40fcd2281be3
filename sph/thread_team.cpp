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

template <class T, class Ready>
void ThreadTeam::spin_then_sleep(std::atomic<T>& word, std::atomic<int>& sleepers, std::chrono::microseconds limit,
                                 Ready ready) {
  if (ready(word.load(std::memory_order_acquire))) return;
  // Spin, polling the clock every 256 pauses, then sleep until ready. The sleepers count
  // is raised before the re-check (seq_cst): the writer, which changes `word` (seq_cst)
  // and then reads the count, either is seen here or sees the sleeper and wakes it.
  const auto until = std::chrono::steady_clock::now() + limit;
  for (int polls = 1; !ready(word.load(std::memory_order_acquire)); ++polls) {
    if (polls % 256 == 0 && std::chrono::steady_clock::now() >= until) {
      sleepers.fetch_add(1, std::memory_order_seq_cst);
      T value;
      while (!ready(value = word.load(std::memory_order_seq_cst))) word.wait(value);
      sleepers.fetch_sub(1, std::memory_order_relaxed);
      return;
    }
    _mm_pause();
  }
}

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
  const int workers = size_ - 1;
  spin_then_sleep(done_, caller_sleepers_, spin_limit_, [workers](int done) { return done == workers; });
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
    spin_then_sleep(generation_, sleepers_, spin_limit_, [seen](unsigned g) { return g != seen; });
    const unsigned now = generation_.load(std::memory_order_acquire);  // moves only at the next dispatch
    seen = now;
    if (stop_) return;
    try {
      fn_(context_, t, size_);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    // seq_cst pairs with the caller's sleepers count and re-check (spin_then_sleep).
    done_.fetch_add(1, std::memory_order_seq_cst);
    if (caller_sleepers_.load(std::memory_order_seq_cst) > 0) done_.notify_all();
  }
}

}  // namespace thermosph
