// thermosph: coupled thermo-mechanical SPH. `thermosph run SCENE.toml --out DIR`.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <iostream>
#include <thread>

#include "app/interrupt.hpp"
#include "app/runner.hpp"
#include "sph/runtime_defaults.hpp"
#include "thermosph_version.hpp"

int main(int argc, char** argv) {
  thermosph::apply_runtime_defaults(argv);
  CLI::App app{"thermosph: explicit SPH solid mechanics with implicit (CVODE/KLU) heat conduction"};
  app.set_version_flag("--version", std::string("thermosph ") + THERMOSPH_VERSION);
  app.require_subcommand(1);
  thermosph::RunOptions opt;
  CLI::App* run = app.add_subcommand("run", "run a scene file");
  run->add_option("scene", opt.scene_path, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("--out,-o", opt.out_dir, "output folder (VTK series, CSV tables, summary.json)")->required();
  run->add_option("--set", opt.overrides,
                  "override a scene key, e.g. --set scene.end_time=1e-5 --set sph.kernel=wendland_c2")
      ->take_all()
      ->allow_extra_args(false);
  // A small multiple of the cores: more threads than that only oversubscribe, and
  // very large counts crash inside the OpenMP runtime.
  const int max_threads = 4 * std::max(1u, std::thread::hardware_concurrency());
  run->add_option("--threads,-j", opt.threads, "OpenMP threads (default: all cores; at most 4 x the cores)")
      ->check(CLI::Range(0, max_threads));
  run->add_flag("--quiet,-q", opt.quiet, "no plan, no progress line");
  run->add_flag("--restart", opt.restart,
                "continue the run in --out from its checkpoint.bin (same scene; end_time and max_steps may change)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  thermosph::install_interrupt_handlers();
  try {
    return thermosph::run_scene(opt);
  } catch (const std::exception& e) {  // last resort: never abort without a message
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
