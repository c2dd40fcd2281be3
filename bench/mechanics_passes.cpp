// Per-pass cost of the explicit mechanics plan, without output: the scene is built
// as the program builds it, run to --warm seconds (so the state is deformed, plastic
// and in contact), then stepped in blocks; each plan step's cost is the minimum over
// blocks of its time per particle-step, which filters out a shared machine's
// interruptions. Threads: OMP_NUM_THREADS. The wait policy is the one thermosph would
// choose (sph/runtime_defaults.hpp: spin on an idle machine, else passive) unless
// OMP_WAIT_POLICY or GOMP_SPINCOUNT is set; the first line says which. The plan's
// row-local steps are fused into sweeps as the program runs them (sph/step.hpp), unless
// --fuse 0 (each step on its own, as listed in the plan); --fuse N sweeps in chunks of N rows.
//
//   ./build/bench/mechanics_passes cases/bar_wall.toml [--set k=v ...] [--warm 10e-6]
//       [--blocks 10] [--steps 200] [--fuse 1024]
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_args.hpp"
#include "io/scene.hpp"
#include "io/scene_builder.hpp"
#include "mechanics/plan.hpp"
#include "sph/runtime_defaults.hpp"

namespace {

constexpr const char* usage =
    "usage: %s SCENE [--set k=v ...] [--warm T] [--blocks B] [--steps S] [--fuse CHUNK]\n"
    "  --warm T      run the scene to T seconds before timing (default 10e-6)\n"
    "  --blocks B    timed blocks, each step's least over them (default 10)\n"
    "  --steps S     steps per block (default 200)\n"
    "  --fuse CHUNK  rows per chunk of the fused sweeps; 0 runs each step on its own (default 1024)\n"
    "threads: OMP_NUM_THREADS\n";

int run(int argc, char** argv);

}  // namespace

int main(int argc, char** argv) {
  thermosph::apply_runtime_defaults(argv);
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::printf(usage, argv[0]);
      return 0;
    }
  try {
    return run(argc, argv);
  } catch (const thermosph::bench::UsageError& e) {
    std::fprintf(stderr, "mechanics_passes: %s\n", e.what());
    std::fprintf(stderr, usage, argv[0]);
    return 2;
  } catch (const std::exception& e) {  // a scene's error names its file, line and key
    std::fprintf(stderr, "mechanics_passes: %s\n", e.what());
    return 2;
  }
}

namespace {

int run(int argc, char** argv) {
  using namespace thermosph;
  using namespace thermosph::bench;
  if (argc < 2 || argv[1][0] == '-') throw UsageError("the first argument is the scene file");
  std::vector<std::string> overrides;
  double warm = 10e-6;
  int blocks = 10, steps = 200, fuse = 1024;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--set")
      overrides.emplace_back(option_value(argc, argv, i));
    else if (a == "--warm")
      warm = number_argument(a, option_value(argc, argv, i));
    else if (a == "--blocks")
      blocks = static_cast<int>(integer_argument(a, option_value(argc, argv, i), 1, INT_MAX));
    else if (a == "--steps")
      steps = static_cast<int>(integer_argument(a, option_value(argc, argv, i), 1, INT_MAX));
    else if (a == "--fuse")
      fuse = static_cast<int>(integer_argument(a, option_value(argc, argv, i), 0, INT_MAX));
    else
      throw UsageError("unknown option " + a);
  }
  Scene scene = load_scene(argv[1], overrides);
  MechanicsState<2> state;
  build_mechanics_state(scene, state);
  auto plan = build_mechanics_plan(state);
  if (fuse > 0) plan = fuse_row_steps(std::move(plan), fuse);
  initialise_mechanics(state);
  while (state.time < warm)
    for (auto& s : plan) s.run(state);
  using clock = std::chrono::steady_clock;
  std::vector<double> best(plan.size(), 1e300);
  double best_total = 1e300;
  for (int b = 0; b < blocks; ++b) {
    std::vector<double> t(plan.size(), 0.0);
    const auto start = clock::now();
    for (int k = 0; k < steps; ++k)
      for (std::size_t i = 0; i < plan.size(); ++i) {
        const auto t0 = clock::now();
        plan[i].run(state);
        t[i] += std::chrono::duration<double>(clock::now() - t0).count();
      }
    best_total = std::min(best_total, std::chrono::duration<double>(clock::now() - start).count());
    for (std::size_t i = 0; i < plan.size(); ++i) best[i] = std::min(best[i], t[i]);
  }
  const double per = 1e9 / (static_cast<double>(steps) * state.particles.real_count());
  std::printf("%d particles, %d threads, %d blocks x %d steps from t = %.3g s; waits: %s\n",
              state.particles.real_count(), omp_get_max_threads(), blocks, steps, warm, wait_policy_report().c_str());
  double sum = 0.0;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    std::printf("%9.1f ns  %s\n", best[i] * per, plan[i].name.c_str());
    sum += best[i] * per;
  }
  std::printf("%9.1f ns  sum of the minima\n%9.1f ns  best block (%.3g particle-steps/s)\n", sum, best_total * per,
              1e9 / (best_total * per));
  return 0;
}

}  // namespace
