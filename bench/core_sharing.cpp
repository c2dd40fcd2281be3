// What two threads share on this machine (issue 9: "check the two-thread speed-up and
// explain what limits it"). Three loops, each run by one thread alone and then by two
// threads at once (each doing the same work as the one alone):
//   latency    one dependent chain of scalar FMAs (x = x a + b): bound by the FMA
//              latency, it leaves the core's pipes mostly idle;
//   throughput 16 independent chains of 4-wide vector FMAs: bound by the FMA pipes;
//   stream     a sum over 256 MB: bound by the memory bandwidth.
// Printed per loop: each thread's rate with two running over its rate alone. On two
// separate physical cores all three stay near 1.0 (memory aside); on two hardware
// threads of one core (SMT siblings, which a VM's vCPUs can be without saying so) the
// latency loop stays near 1.0 and the throughput loop falls to about 0.5.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <vector>

namespace {

double latency_chain(long steps) {
  double x = 1.0;
  const double a = 0.999999, b = 1e-7;
  for (long i = 0; i < steps; ++i) x = x * a + b;
  return x;
}

double throughput_chains(long steps) {
  // 16 independent chains of 4-wide vectors: more than the FMA latency times the FMA
  // pipes, so the pipes, not the latency, bound it.
  typedef double v4 __attribute__((vector_size(32)));
  constexpr int chains = 16;
  v4 x[chains];
  for (int c = 0; c < chains; ++c) x[c] = v4{1.0, 1.1, 1.2, 1.3} + 1e-3 * c;
  const double a = 0.999999, b = 1e-7;
  for (long i = 0; i < steps; ++i)
#pragma GCC unroll 16
    for (int c = 0; c < chains; ++c) x[c] = x[c] * a + b;
  double sum = 0.0;
  for (int c = 0; c < chains; ++c) sum += x[c][0] + x[c][1] + x[c][2] + x[c][3];
  return sum;
}

double stream_sum(const std::vector<double>& data, int passes) {
  double sum = 0.0;
  for (int p = 0; p < passes; ++p)
#pragma omp simd reduction(+ : sum)
    for (std::size_t i = 0; i < data.size(); ++i) sum += data[i];
  return sum;
}

template <class F>
double seconds_of(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Best of `rounds` of: f run by `threads` threads at once; returns the slowest thread's time.
template <class F>
double best_time(int threads, int rounds, F&& f) {
  double best = 1e300;
  for (int r = 0; r < rounds; ++r) {
    double slowest = 0.0;
#pragma omp parallel num_threads(threads) reduction(max : slowest)
    {
#pragma omp barrier
      slowest = seconds_of([&] { f(omp_get_thread_num()); });
    }
    best = std::min(best, slowest);
  }
  return best;
}

volatile double sink;

}  // namespace

int main() {
  const long chain_steps = 400'000'000, wide_steps = 100'000'000;
  const std::size_t stream_doubles = 32u << 20;  // 256 MB per thread
  std::vector<std::vector<double>> data(2, std::vector<double>(stream_doubles, 1.0));
  const int rounds = 3;
  struct Loop {
    const char* name;
    double one, two;
  } loops[3] = {{"latency (1 FMA chain)", 0, 0}, {"throughput (16x4 FMA chains)", 0, 0}, {"stream (256 MB sum)", 0, 0}};
  auto latency = [&](int) { sink = latency_chain(chain_steps); };
  auto throughput = [&](int) { sink = throughput_chains(wide_steps); };
  auto stream = [&](int t) { sink = stream_sum(data[t], 4); };
  loops[0].one = best_time(1, rounds, latency);
  loops[0].two = best_time(2, rounds, latency);
  loops[1].one = best_time(1, rounds, throughput);
  loops[1].two = best_time(2, rounds, throughput);
  loops[2].one = best_time(1, rounds, stream);
  loops[2].two = best_time(2, rounds, stream);
  std::printf("%-28s %10s %10s %22s\n", "loop", "1 thread s", "2 threads s", "per-thread rate 2 vs 1");
  for (const Loop& l : loops) std::printf("%-28s %10.3f %10.3f %22.2f\n", l.name, l.one, l.two, l.one / l.two);
  std::printf("(near 1.0: the threads do not share that resource; near 0.5: they share it)\n");
  return 0;
}
