// thermosph: coupled thermo-mechanical SPH. `thermosph run SCENE.toml --out DIR`.
#include <CLI/CLI.hpp>
#include <iostream>

#include "app/runner.hpp"
#include "thermosph_version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"thermosph: explicit SPH solid mechanics with implicit (CVODE/KLU) heat conduction"};
  app.set_version_flag("--version", std::string("thermosph ") + THERMOSPH_VERSION);
  app.require_subcommand(1);
  thermosph::RunOptions opt;
  CLI::App* run = app.add_subcommand("run", "run a scene file");
  run->add_option("scene", opt.scene_path, "scene file (TOML)")->required()->check(CLI::ExistingFile);
  run->add_option("--out,-o", opt.out_dir, "output folder (VTK series, CSV tables, summary.json)")->required();
  run->add_option("--set", opt.overrides, "override a scene key, e.g. --set scene.end_time=1e-5 --set sph.kernel=wendland_c2")
      ->take_all()->allow_extra_args(false);
  run->add_option("--threads,-j", opt.threads, "OpenMP threads (default: all cores)")->check(CLI::NonNegativeNumber);
  run->add_flag("--quiet,-q", opt.quiet, "no plan, no progress line");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return thermosph::run_scene(opt);
}
