#include "app/thermal_run.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/interrupt.hpp"
#include "app/run_summary.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/scene_builder.hpp"
#include "io/vtk_output.hpp"
#include "mechanics/geometry.hpp"
#include "sph/errors.hpp"
#include "sph/runtime_defaults.hpp"
#include "thermosph_version.hpp"

namespace thermosph {

namespace {

template <int D>
int run_thermal(const Scene& scene, const RunOptions& opt) {
  using Clock = std::chrono::steady_clock;
  ConductionProblem<D> problem;
  std::vector<double> temperature;
  std::vector<int> body_of;
  try {
    build_conduction_problem(scene, problem, temperature, body_of);
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  std::error_code ec;
  const int n = problem.size();
  // Restart: continue from the folder's checkpoint; a fresh run claims its folder.
  ThermalResume resume;
  const std::string checkpoint_path = opt.out_dir + "/checkpoint.bin";
  const std::string fingerprint = scene_fingerprint(read_file_text(opt.scene_path), opt.overrides);
  if (opt.restart) {
    try {
      read_thermal_checkpoint(checkpoint_path, fingerprint, resume, static_cast<std::size_t>(n));
    } catch (const ConfigError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 2;
    }
    temperature = resume.temperature;
  } else {
    std::filesystem::create_directories(opt.out_dir, ec);
    if (ec) {
      std::cerr << "error: cannot create output folder " << opt.out_dir << ": " << ec.message() << "\n";
      return 1;
    }
    claim_run_outputs(opt.out_dir);
    std::filesystem::remove(checkpoint_path, ec);
  }
  const double spectral = problem.op().spectral_bound();
  const double explicit_dt = spectral > 0 ? 2.0 / spectral : 0.0;

  // Output store: only the fields a thermal scene has.
  ParticleStore<D> store;
  for (Field f : {Field::Position, Field::Temperature, Field::Density, Field::Mass, Field::SmoothingLength,
                  Field::BodyId, Field::ParticleId})
    store.allocate(f);
  // (r, z): also the ring's mass, as a mechanics scene writes it (mass is the planar rho dr dz).
  if (problem.axisymmetric) store.allocate(Field::RingMass);
  store.resize(n, 0);
  for (int j = 0; j < n; ++j) {
    store.template get<Field::Position>()[j] = problem.position[j];
    store.template get<Field::Density>()[j] = problem.density[j];
    store.template get<Field::Mass>()[j] = problem.mass[j];
    store.template get<Field::SmoothingLength>()[j] = problem.smoothing_length[j];
    store.template get<Field::BodyId>()[j] = body_of[j];
    store.template get<Field::ParticleId>()[j] = j;
    if (problem.axisymmetric) store.template get<Field::RingMass>()[j] = problem.heat_mass(j);
  }
  std::vector<int> probe_rows;
  for (const auto& pr : scene.probes) {
    int best = 0;
    double bd = 1e300;
    for (int j = 0; j < n; ++j) {
      const double d = (problem.position[j] - head_of<D>(pr.position)).norm();
      if (body_of[j] == pr.body && d < bd) {
        bd = d;
        best = j;
      }
    }
    probe_rows.push_back(best);
  }

  // What the particles are, and the unit of the heat content.
  const std::string model = D == 3                 ? "3D"
                            : problem.axisymmetric ? "axisymmetric (r, z): each particle a ring about the axis"
                                                   : "2D, per unit depth";
  const char* heat_key = D == 2 && !problem.axisymmetric ? "heat_content_J_per_m" : "heat_content_J";
  if (!opt.quiet)
    std::cout << "thermosph " << THERMOSPH_VERSION << ": thermal scene '" << scene.name << "' (" << scene.file << "), "
              << n << " particles (" << model << "), " << problem.neighbours().entries() << " neighbour entries, "
              << problem.op().matrix().nonZeros() << " non-zeros\n"
              << "plan: no mechanics (no stress, no momentum equation, no mechanical time step); conduction operator "
                 "assembled once, integrated by the chosen solver between output times\n"
              << "heat solver: " << heat_solver_name(scene.thermal.solver) << " (" << scene.thermal.solver_reason
              << ")\n"
              << "explicit stability limit 2/|L| = " << explicit_dt << " s; end time = " << scene.end_time / explicit_dt
              << " x that\n";

  VtkSeries vtk =
      opt.restart ? VtkSeries(opt.out_dir, "particles", resume.vtk_entries) : VtkSeries(opt.out_dir, "particles");
  if (scene.output.vtk) vtk.set_revolved_copies(scene.output.revolved_copies);
  std::ostringstream history;
  history << "time,t_min,t_max,t_mean,heat_content";
  for (const auto& pr : scene.probes) history << ',' << pr.name << "_temperature";
  history << '\n';
  auto record = [&](double t) {
    double lo = 1e300, hi = -1e300, mean = 0.0;
    // The mean by mass (the rings' when axisymmetric: a plain mean over rings would
    // weigh the axis as much as the rim).
    double mass = 0.0;
    for (int j = 0; j < n; ++j) {
      lo = std::min(lo, temperature[j]);
      hi = std::max(hi, temperature[j]);
      mean += problem.heat_mass(j) * temperature[j];
      mass += problem.heat_mass(j);
    }
    mean /= mass;
    history << std::setprecision(10) << t << ',' << lo << ',' << hi << ',' << mean << ','
            << problem.heat_content(temperature.data());
    for (int r : probe_rows) history << ',' << temperature[r];
    history << '\n';
  };
  auto snapshot = [&](double t) {
    std::copy(temperature.begin(), temperature.end(), store.template get<Field::Temperature>().begin());
    if (scene.output.vtk) vtk.write(store, t);
    write_file_atomic(opt.out_dir + "/history.csv", history.str());
  };

  const double heat0 = opt.restart ? resume.heat0 : problem.heat_content(temperature.data());
  const auto start = Clock::now();
  std::string status = "completed", message;
  int code = 0;
  std::unique_ptr<HeatIntegrator> integrator;
  HeatSolverStats solver_totals;  ///< over integrator restarts (checkpoints)
  double t = opt.restart ? resume.time : 0.0;
  const double checkpoint_interval = scene.output.checkpoint_interval;
  double next_checkpoint = checkpoint_interval > 0.0
                               ? (std::floor(t / checkpoint_interval * (1.0 + 1e-9)) + 1.0) * checkpoint_interval
                               : std::numeric_limits<double>::infinity();
  auto save_checkpoint = [&](int next_output) {
    ThermalResume r;
    r.next_output = next_output;
    r.time = t;
    r.heat0 = heat0;
    r.solver = solver_totals;
    r.temperature = temperature;
    r.vtk_entries = vtk.entries();
    r.history = history.str();
    write_thermal_checkpoint(checkpoint_path, fingerprint, r);
  };
  try {
    integrator = make_heat_integrator(problem, scene.thermal.solver, t, temperature.data());
    int first = 1;
    if (opt.restart) {
      history.str("");
      history << resume.history;
      first = resume.next_output;
      solver_totals = resume.solver;
      if (!opt.quiet) std::cout << "restarted from " << checkpoint_path << " at t = " << t << " s\n";
    } else {
      record(0.0);
      snapshot(0.0);
    }
    const double dt_out = scene.output.interval;
    for (int i = first; t < scene.end_time * (1 - 1e-12); ++i) {
      const double target = std::min(scene.end_time, i * dt_out);
      integrator->advance_to(target, temperature.data());
      t = target;
      for (double v : temperature)
        if (!std::isfinite(v))
          throw InstabilityError("unstable at t = " + std::to_string(target) + " s: non-finite temperature", 0, target,
                                 -1);
      record(t);
      snapshot(t);
      if (!opt.quiet) std::fprintf(stderr, "%5.1f%%  t = %.4g s\n", 100.0 * t / scene.end_time, t);
      if (t >= next_checkpoint * (1.0 - 1e-12) && t < scene.end_time * (1.0 - 1e-12)) {
        // CVODE's history is not saved: the running integrator restarts here as a
        // restarted run's will, so both continue bit for bit alike.
        solver_totals.accumulate(integrator->stats());  // restart zeroes CVODE's counters
        integrator->restart(t, temperature.data());
        save_checkpoint(i + 1);
        while (next_checkpoint <= t * (1.0 + 1e-12)) next_checkpoint += checkpoint_interval;
      }
      if (interrupt_signal()) {
        status = "interrupted";
        code = 128 + interrupt_signal();
        save_checkpoint(i + 1);
        break;
      }
    }
  } catch (const std::exception& e) {
    // 3: unstable; 4: the solver gave up; 1: anything else (I/O, a full disk).
    const bool unstable = dynamic_cast<const InstabilityError*>(&e) != nullptr;
    const bool solver = dynamic_cast<const SolverError*>(&e) != nullptr;
    status = unstable ? "unstable" : solver ? "solver failed" : "failed";
    message = e.what();
    std::cerr << "error: at t = " << t << " s: " << e.what() << "\nthe last good output is kept in " << opt.out_dir
              << "\n";
    try {
      write_file_atomic(opt.out_dir + "/history.csv", history.str());
    } catch (const std::exception&) {
      // the same failure (a full disk) may stop this too; the message above stands
    }
    code = unstable ? 3 : solver ? 4 : 1;
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  nlohmann::json s = summary_header(scene, opt, status, message, "heat conduction, particles fixed; " + model);
  s["particles"] = n;
  s["simulated_time_s"] = t;
  s["wall_time_s"] = wall;
  s["threads"] = omp_get_max_threads();
  s["thread_waits"] = wait_policy_report();
  s["matrix_nonzeros"] = problem.op().matrix().nonZeros();
  s["explicit_stability_limit_s"] = explicit_dt;
  s["end_time_over_explicit_limit"] = explicit_dt > 0 ? scene.end_time / explicit_dt : 0.0;
  if (integrator) {
    const HeatSolverStats st = HeatSolverStats(solver_totals).accumulate(integrator->stats());
    s["solver"] = solver_summary(scene.thermal.solver, st);
    s["solver"]["choice"] = scene.thermal.solver_reason;
    if (!opt.quiet)
      std::cout << "solver " << integrator->name() << ": " << st.steps << " steps, " << st.rhs_evaluations << " RHS, "
                << st.jacobian_evaluations << " Jacobian evaluations, " << st.nonlinear_iterations << " Newton and "
                << st.linear_iterations << " linear iterations, " << st.error_test_failures << " error-test failures, "
                << st.linear_setups << " linear-solver setups, " << st.factorisations << " factorisations/AMG builds ("
                << st.factorisation_seconds << " s)\n";
  }
  double lo = 1e300, hi = -1e300;
  for (double v : temperature) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  s["temperature_K"] = {{"min", lo}, {"max", hi}};
  s["geometry"] = geometry_name(scene.mechanics.geometry);
  s[heat_key] = {{"initial", heat0}, {"final", problem.heat_content(temperature.data())}};
  if (!write_summary(opt.out_dir, s) && code == 0) code = 1;
  if (!opt.quiet && code == 0)
    std::cout << "done: " << wall << " s wall\n"
              << (scene.output.vtk ? "ParaView: open " + std::filesystem::absolute(vtk.pvd_path()).string()
                                   : std::string())
              << (vtk.revolved_pvd_path().empty() ? std::string()
                                                  : "\nParaView, revolved into 3D: open " +
                                                        std::filesystem::absolute(vtk.revolved_pvd_path()).string())
              << "\n";
  return code;
}

}  // namespace

int run_thermal_scene(const Scene& scene, const RunOptions& opt) {
  return scene.dimension == 3 ? run_thermal<3>(scene, opt) : run_thermal<2>(scene, opt);
}

}  // namespace thermosph
