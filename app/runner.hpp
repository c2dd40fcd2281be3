#pragma once
// Runs one scene end to end: parse, build, plan, time loop, outputs. Used by the
// `thermosph` program, the benchmarks and the regression tests.
#include <string>
#include <vector>

namespace thermosph {

struct RunOptions {
  std::string scene_path;
  std::string out_dir;
  std::vector<std::string> overrides;  ///< "key=value" (--set)
  int threads = 0;                     ///< 0: OpenMP default
  bool quiet = false;                  ///< no progress, no plan
  bool restart = false;                ///< continue from out_dir/checkpoint.bin
};

/// Exit codes: 0 success, 2 configuration error, 3 instability, 1 other failure.
int run_scene(const RunOptions& options);

}  // namespace thermosph
