#include "app/runner.hpp"

#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/build_state.hpp"
#include "app/run_summary.hpp"
#include "app/thermal_run.hpp"
#include "io/atomic_file.hpp"
#include "io/scene.hpp"
#include "io/vtk_output.hpp"
#include "mechanics/plan.hpp"
#include "sph/errors.hpp"
#include "thermosph_version.hpp"

namespace thermosph {

namespace {

using Clock = std::chrono::steady_clock;

/// Impact-face measures of one body: length along the impact axis and width of
/// the face, both as the extent of particle centres plus one initial spacing.
struct BodyShape {
  double length = 0.0, face_width = 0.0, max_plastic_strain = 0.0;
};

BodyShape measure_body(const MechanicsState<2>& s, int b) {
  const auto& x = s.particles.get<Field::Position>();
  const auto& body = s.particles.get<Field::BodyId>();
  const auto& eps = s.particles.get<Field::EffectivePlasticStrain>();
  const Body<2>& info = s.bodies[b];
  const int axis = std::abs(info.initial_velocity[1]) > std::abs(info.initial_velocity[0]) ? 1 : 0;
  const int other = 1 - axis;
  const bool forward = info.initial_velocity[axis] >= 0.0;
  double lo = 1e300, hi = -1e300;
  BodyShape shape;
  for (int j = 0; j < s.particles.real_count(); ++j)
    if (body[j] == b) {
      lo = std::min(lo, x[j][axis]);
      hi = std::max(hi, x[j][axis]);
      shape.max_plastic_strain = std::max(shape.max_plastic_strain, eps[j]);
    }
  shape.length = hi - lo + info.spacing[axis];
  const double face = forward ? hi : lo;
  double wlo = 1e300, whi = -1e300;
  for (int j = 0; j < s.particles.real_count(); ++j)
    if (body[j] == b && std::abs(x[j][axis] - face) < info.spacing[axis]) {
      wlo = std::min(wlo, x[j][other]);
      whi = std::max(whi, x[j][other]);
    }
  shape.face_width = whi - wlo + info.spacing[other];
  return shape;
}

class Progress {
 public:
  Progress(double end_time, bool enabled) : end_(end_time), enabled_(enabled), tty_(isatty(2)), start_(Clock::now()) {}
  void update(double t, long steps, bool force = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double wall = std::chrono::duration<double>(now - start_).count();
    const double frac = std::min(1.0, t / end_);
    if (tty_) {
      if (!force && std::chrono::duration<double>(now - last_).count() < 0.25) return;
    } else {
      if (!force && frac < next_fraction_) return;
      next_fraction_ = std::floor(frac * 10.0 + 1e-9) / 10.0 + 0.1;
    }
    last_ = now;
    const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
    std::ostringstream line;
    line << std::fixed << std::setprecision(1) << std::setw(5) << 100.0 * frac << "%  t = " << std::scientific
         << std::setprecision(3) << t << " s  " << std::fixed << std::setprecision(0) << steps / std::max(wall, 1e-9)
         << " steps/s  ETA " << std::setprecision(1) << eta << " s";
    if (tty_)
      std::fprintf(stderr, "\r%s   ", line.str().c_str());
    else
      std::fprintf(stderr, "%s\n", line.str().c_str());
  }
  void done() {
    if (enabled_ && tty_) std::fprintf(stderr, "\n");
  }

 private:
  double end_;
  bool enabled_, tty_;
  Clock::time_point start_, last_{};
  double next_fraction_ = 0.0;
};

std::string csv_number(double v) {
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

}  // namespace

int run_scene(const RunOptions& opt) {
  Scene scene;
  MechanicsState<2> state;
  std::vector<MechanicsStep<2>> plan;
  std::vector<int> probe_ids;
  try {
    scene = load_scene(opt.scene_path, opt.overrides);
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (scene.physics == Physics::Thermal) return run_thermal_scene(scene, opt);
  try {
    build_mechanics_state(scene, state);
    probe_ids = locate_probes(scene, state);
    plan = build_mechanics_plan(state);
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  const int threads = omp_get_max_threads();

  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  if (ec) {
    std::cerr << "error: cannot create output folder " << opt.out_dir << ": " << ec.message() << "\n";
    return 1;
  }
  if (!opt.quiet) {
    std::cout << "thermosph " << THERMOSPH_VERSION << ": scene '" << scene.name << "' (" << scene.file << "), "
              << state.particles.real_count() << " particles, plane strain, " << threads << " thread(s)\n"
              << "plan of one mechanical step:\n"
              << describe_plan(plan);
  }

  VtkSeries vtk(opt.out_dir, "particles");
  std::ostringstream history, energy;
  history << "time";
  for (const auto& p : scene.probes)
    for (const char* c : {"_x", "_y", "_ux", "_uy", "_eps_p"}) history << ',' << p.name << c;
  history << '\n';
  energy << "time,step,kinetic,internal,plastic_dissipation,viscous_dissipation,wall_work,total,relative_drift\n";

  double max_drift = 0.0;
  auto record = [&] {
    const auto& x = state.particles.get<Field::Position>();
    const auto& x0 = state.particles.get<Field::ReferencePosition>();
    const auto& eps = state.particles.get<Field::EffectivePlasticStrain>();
    history << csv_number(state.time);
    for (int pid : probe_ids) {
      const int j = state.index_of_id[pid];
      history << ',' << csv_number(x[j][0]) << ',' << csv_number(x[j][1]) << ',' << csv_number(x[j][0] - x0[j][0])
              << ',' << csv_number(x[j][1] - x0[j][1]) << ',' << csv_number(eps[j]);
    }
    history << '\n';
    const EnergyReport r = energy_report(state);
    max_drift = std::max(max_drift, std::abs(r.drift));
    energy << csv_number(state.time) << ',' << state.step << ',' << csv_number(r.kinetic) << ','
           << csv_number(r.internal) << ',' << csv_number(r.plastic) << ',' << csv_number(r.viscous) << ','
           << csv_number(r.wall_work) << ',' << csv_number(r.total) << ',' << csv_number(r.drift) << '\n';
  };
  auto flush_tables = [&] {
    write_file_atomic(opt.out_dir + "/history.csv", history.str());
    write_file_atomic(opt.out_dir + "/energy.csv", energy.str());
  };

  std::vector<double> step_seconds(plan.size(), 0.0);
  const auto wall_start = Clock::now();
  std::string status = "completed", message;
  int exit_code = 0;
  Progress progress(scene.end_time, !opt.quiet);
  try {
    initialise_mechanics(state);
    record();
    if (scene.output.vtk) vtk.write(state.particles, state.time);
    flush_tables();
    double next_snapshot = scene.output.interval;
    double next_record = scene.output.history_interval;
    const double end = scene.end_time;
    while (state.time < end * (1.0 - 1e-12)) {
      if (state.step >= scene.max_steps) {
        status = "stopped at max_steps";
        break;
      }
      // Land exactly on the end time (the leapfrog accepts a variable dt).
      if (state.time + state.dt > end) state.dt = end - state.time;
      for (std::size_t i = 0; i < plan.size(); ++i) {
        const auto t0 = Clock::now();
        plan[i].run(state);
        step_seconds[i] += std::chrono::duration<double>(Clock::now() - t0).count();
      }
      const bool record_now =
          scene.output.history_interval > 0.0 ? state.time >= next_record * (1.0 - 1e-12) : state.step % 10 == 0;
      if (record_now) {
        record();
        if (scene.output.history_interval > 0.0)
          while (next_record <= state.time * (1.0 + 1e-12)) next_record += scene.output.history_interval;
      }
      if (state.time >= next_snapshot * (1.0 - 1e-9)) {
        if (scene.output.vtk) vtk.write(state.particles, state.time);
        flush_tables();
        while (next_snapshot <= state.time * (1.0 + 1e-9)) next_snapshot += scene.output.interval;
      }
      progress.update(state.time, state.step);
    }
    progress.update(state.time, state.step, true);
    record();
    if (scene.output.vtk && (vtk.snapshots() == 0 || state.time > 0)) {
      // The last snapshot is at end_time unless the interval already landed there.
      if (next_snapshot - scene.output.interval < state.time * (1.0 - 1e-9)) vtk.write(state.particles, state.time);
    }
    flush_tables();
  } catch (const InstabilityError& e) {
    progress.done();
    status = "unstable";
    message = e.what();
    std::cerr << "error: " << e.what() << "\n"
              << "the last good output is kept in " << opt.out_dir << " (" << vtk.snapshots() << " snapshots)\n";
    flush_tables();
    exit_code = 3;
  } catch (const std::exception& e) {
    // Anything else (a VTK write that failed, a full disk, particles spread too far
    // for the neighbour grid): report it, keep what was written, exit 1.
    progress.done();
    status = "failed";
    message = e.what();
    std::cerr << "error: at step " << state.step << ", t = " << state.time << " s: " << e.what() << "\n"
              << "the output written so far is kept in " << opt.out_dir << "\n";
    try {
      flush_tables();
    } catch (const std::exception&) {
      // the same failure (e.g. a full disk) may stop this too; the message above stands
    }
    exit_code = 1;
  }
  progress.done();
  const double wall = std::chrono::duration<double>(Clock::now() - wall_start).count();

  nlohmann::json summary = summary_header(scene, opt, status, message, "2D plane strain");
  summary["particles"] = state.particles.real_count();
  summary["steps"] = state.step;
  summary["simulated_time_s"] = state.time;
  summary["wall_time_s"] = wall;
  summary["particle_steps_per_second"] =
      wall > 0 ? state.particles.real_count() * static_cast<double>(state.step) / wall : 0.0;
  summary["threads"] = threads;
  summary["neighbour_rebuilds"] = state.rebuilds;
  summary["last_dt_s"] = state.dt;
  double max_eps = 0.0;
  nlohmann::json bodies = nlohmann::json::array();
  for (int b = 0; b < static_cast<int>(state.bodies.size()); ++b) {
    const BodyShape shape = measure_body(state, b);
    max_eps = std::max(max_eps, shape.max_plastic_strain);
    bodies.push_back({{"name", state.bodies[b].name},
                      {"final_length_m", shape.length},
                      {"impact_face_width_m", shape.face_width},
                      {"max_effective_plastic_strain", shape.max_plastic_strain}});
  }
  summary["bodies"] = bodies;
  nlohmann::json timing = nlohmann::json::array();
  for (std::size_t i = 0; i < plan.size(); ++i)
    timing.push_back({{"step", plan[i].name}, {"seconds", step_seconds[i]}});
  summary["plan_timing"] = timing;
  summary["max_effective_plastic_strain"] = max_eps;
  summary["max_abs_energy_drift"] = max_drift;
  const EnergyReport r = energy_report(state);
  summary["energy_J_per_m"] = {{"kinetic", r.kinetic},
                               {"internal", r.internal},
                               {"plastic_dissipation", r.plastic},
                               {"viscous_dissipation", r.viscous},
                               {"wall_work", r.wall_work},
                               {"total", r.total},
                               {"initial_total", state.energy.initial_total},
                               {"relative_drift", r.drift}};
  write_file_atomic(opt.out_dir + "/summary.json", summary.dump(2) + "\n");
  if (!opt.quiet && exit_code == 0) {
    std::cout << "done: " << state.step << " steps, " << std::setprecision(4) << wall << " s wall, "
              << summary["particle_steps_per_second"].get<double>() << " particle-steps/s\n"
              << "ParaView: open " << fs::absolute(vtk.pvd_path()).string() << "\n"
              << "tables:   " << fs::absolute(opt.out_dir).string() << "/{history,energy}.csv, summary.json\n";
  }
  return exit_code;
}

}  // namespace thermosph
