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
#include "sph/errors.hpp"
#include "thermosph_version.hpp"

namespace thermosph {

void build_conduction_problem(const Scene& scene, ConductionProblem<2>& p, std::vector<double>& temperature,
                              std::vector<int>& body_of) {
  using Kind = ThermalBcSpec::Kind;
  // Mirror walls first: they decide which block faces are closed.
  for (const auto& bc : scene.thermal_bcs) {
    if (bc.kind != Kind::Dirichlet && bc.kind != Kind::Insulated) continue;
    ThermalWall<2> w;
    w.point = Vec<2>(bc.point[0], bc.point[1]);
    w.normal = Vec<2>(bc.normal[0], bc.normal[1]).normalized();
    w.temperature = bc.temperature;
    w.insulated = bc.kind == Kind::Insulated;
    p.walls.push_back(w);
  }
  struct Faces {
    double length[4];
    Vec<2> centre[4];
    Vec<2> outward[4];
  };
  std::vector<Faces> faces;
  for (int b = 0; b < static_cast<int>(scene.bodies.size()); ++b) {
    const BodySpec& spec = scene.bodies[b];
    const Material& mat = scene.materials[spec.material];
    const ThermalMaterial& tm = scene.thermal_materials[spec.material];
    const double dx = spec.size[0] / spec.cells[0], dy = spec.size[1] / spec.cells[1];
    for (int iy = 0; iy < spec.cells[1]; ++iy)
      for (int ix = 0; ix < spec.cells[0]; ++ix) {
        const Vec<2> x(spec.min[0] + (ix + 0.5) * dx, spec.min[1] + (iy + 0.5) * dy);
        p.position.push_back(x);
        p.mass.push_back(mat.density * dx * dy);
        p.density.push_back(mat.density);
        p.smoothing_length.push_back(scene.mechanics.h_factor * std::sqrt(dx * dy));
        p.conductivity.push_back(tm.conductivity);
        p.specific_heat.push_back(tm.specific_heat);
        p.material.push_back(spec.material);
        temperature.push_back(initial_temperature(scene, b, x));
        body_of.push_back(b);
        // Block faces this particle sits on: x-min, x-max, y-min, y-max.
        Faces f{};
        const bool on[4] = {ix == 0, ix == spec.cells[0] - 1, iy == 0, iy == spec.cells[1] - 1};
        const Vec<2> out[4] = {Vec<2>(-1, 0), Vec<2>(1, 0), Vec<2>(0, -1), Vec<2>(0, 1)};
        const double half[4] = {0.5 * dx, 0.5 * dx, 0.5 * dy, 0.5 * dy};
        const double len[4] = {dy, dy, dx, dx};
        for (int s = 0; s < 4; ++s) {
          f.outward[s] = out[s];
          f.centre[s] = x + half[s] * out[s];
          f.length[s] = on[s] ? len[s] : 0.0;
        }
        faces.push_back(f);
      }
  }
  for (const auto& m : scene.thermal_materials) p.dependence.push_back(m.dependence);
  p.kernel = scene.mechanics.kernel;
  p.mean = scene.thermal.mean;
  p.eta_factor = scene.thermal.eta;
  p.normalise = scene.thermal.normalise;
  const int n = static_cast<int>(p.position.size());
  p.boundary.resize(n);
  // A block face is free unless it lies on a mirror wall's plane facing it.
  auto covered = [&](const Vec<2>& centre, const Vec<2>& outward) {
    for (const auto& w : p.walls)
      if (std::abs((centre - w.point).dot(w.normal)) < 1e-9 * (1.0 + centre.norm()) && outward.dot(w.normal) < -0.99)
        return true;
    return false;
  };
  auto in_box = [](const ThermalBcSpec& bc, const Vec<2>& x) {
    return x[0] >= bc.box_min[0] && x[0] <= bc.box_max[0] && x[1] >= bc.box_min[1] && x[1] <= bc.box_max[1];
  };
  for (const auto& bc : scene.thermal_bcs) {
    if (bc.kind == Kind::Fixed) {
      int count = 0;
      for (int j = 0; j < n; ++j)
        if (in_box(bc, p.position[j])) {
          p.boundary.fixed[j] = 1;
          temperature[j] = bc.temperature;
          ++count;
        }
      if (count == 0)
        throw ConfigError("thermal_bc.min", "", "the box of this fixed-temperature condition contains no particle",
                          scene.file, bc.line);
      continue;
    }
    if (bc.kind != Kind::Convection && bc.kind != Kind::Flux) continue;
    int count = 0;
    for (int j = 0; j < n; ++j) {
      double length = 0.0;
      for (int s = 0; s < 4; ++s)
        if (faces[j].length[s] > 0.0 && !covered(faces[j].centre[s], faces[j].outward[s]) &&
            in_box(bc, faces[j].centre[s]))
          length += faces[j].length[s];
      if (length == 0.0) continue;
      ++count;
      // Several conditions on one particle: lengths add; convection keeps the last h.
      if (bc.kind == Kind::Convection) {
        p.boundary.convection_h[j] = bc.h;
        p.boundary.convection_t_inf[j] = bc.t_inf;
      } else {
        p.boundary.flux[j] = bc.flux;
      }
      p.boundary.surface_length[j] = std::max(p.boundary.surface_length[j], length);
    }
    if (count == 0)
      throw ConfigError("thermal_bc.kind", "", "this condition found no free surface (inside its box, if any)",
                        scene.file, bc.line);
  }
  p.setup(temperature);
}

int run_thermal_scene(const Scene& scene, const RunOptions& opt) {
  using Clock = std::chrono::steady_clock;
  ConductionProblem<2> problem;
  std::vector<double> temperature;
  std::vector<int> body_of;
  try {
    build_conduction_problem(scene, problem, temperature, body_of);
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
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
  ParticleStore<2> store;
  for (Field f : {Field::Position, Field::Temperature, Field::Density, Field::Mass, Field::SmoothingLength,
                  Field::BodyId, Field::ParticleId})
    store.allocate(f);
  store.resize(n, 0);
  for (int j = 0; j < n; ++j) {
    store.get<Field::Position>()[j] = problem.position[j];
    store.get<Field::Density>()[j] = problem.density[j];
    store.get<Field::Mass>()[j] = problem.mass[j];
    store.get<Field::SmoothingLength>()[j] = problem.smoothing_length[j];
    store.get<Field::BodyId>()[j] = body_of[j];
    store.get<Field::ParticleId>()[j] = j;
  }
  std::vector<int> probe_rows;
  for (const auto& pr : scene.probes) {
    int best = 0;
    double bd = 1e300;
    for (int j = 0; j < n; ++j) {
      const double d = (problem.position[j] - Vec<2>(pr.position[0], pr.position[1])).norm();
      if (body_of[j] == pr.body && d < bd) {
        bd = d;
        best = j;
      }
    }
    probe_rows.push_back(best);
  }

  if (!opt.quiet)
    std::cout << "thermosph " << THERMOSPH_VERSION << ": thermal scene '" << scene.name << "' (" << scene.file << "), "
              << n << " particles (2D, per unit depth), " << problem.neighbours().entries() << " neighbour entries, "
              << problem.op().matrix().nonZeros() << " non-zeros\n"
              << "plan: no mechanics (no stress, no momentum equation, no mechanical time step); conduction operator "
                 "assembled once, integrated by the chosen solver between output times\n"
              << "heat solver: " << heat_solver_name(scene.thermal.solver) << " (" << scene.thermal.solver_reason
              << ")\n"
              << "explicit stability limit 2/|L| = " << explicit_dt << " s; end time = " << scene.end_time / explicit_dt
              << " x that\n";

  VtkSeries vtk =
      opt.restart ? VtkSeries(opt.out_dir, "particles", resume.vtk_entries) : VtkSeries(opt.out_dir, "particles");
  std::ostringstream history;
  history << "time,t_min,t_max,t_mean,heat_content";
  for (const auto& pr : scene.probes) history << ',' << pr.name << "_temperature";
  history << '\n';
  auto record = [&](double t) {
    double lo = 1e300, hi = -1e300, mean = 0.0;
    for (double v : temperature) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      mean += v / n;
    }
    history << std::setprecision(10) << t << ',' << lo << ',' << hi << ',' << mean << ','
            << problem.heat_content(temperature.data());
    for (int r : probe_rows) history << ',' << temperature[r];
    history << '\n';
  };
  auto snapshot = [&](double t) {
    std::copy(temperature.begin(), temperature.end(), store.get<Field::Temperature>().begin());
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
  nlohmann::json s =
      summary_header(scene, opt, status, message, "2D heat conduction (per unit depth), particles fixed");
  s["particles"] = n;
  s["simulated_time_s"] = t;
  s["wall_time_s"] = wall;
  s["threads"] = omp_get_max_threads();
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
  s["heat_content_J_per_m"] = {{"initial", heat0}, {"final", problem.heat_content(temperature.data())}};
  if (!write_summary(opt.out_dir, s) && code == 0) code = 1;
  if (!opt.quiet && code == 0)
    std::cout << "done: " << wall << " s wall\n"
              << (scene.output.vtk ? "ParaView: open " + std::filesystem::absolute(vtk.pvd_path()).string()
                                   : std::string())
              << "\n";
  return code;
}

}  // namespace thermosph
