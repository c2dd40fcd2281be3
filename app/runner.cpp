#include "app/runner.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "app/interrupt.hpp"
#include "app/run_summary.hpp"
#include "app/thermal_run.hpp"
#include "coupling/thermal_coupling.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/scene.hpp"
#include "io/scene_builder.hpp"
#include "io/vtk_output.hpp"
#include "mechanics/body_shape.hpp"
#include "mechanics/geometry.hpp"
#include "mechanics/plan.hpp"
#include "sph/errors.hpp"
#include "sph/parallel.hpp"
#include "sph/runtime_defaults.hpp"
#include "sph/thread_team.hpp"
#include "thermosph_version.hpp"

namespace thermosph {

namespace {

using Clock = std::chrono::steady_clock;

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

template <int D>
double kinetic_energy(const MechanicsState<D>& s) {
  const auto& v = s.particles.template get<Field::Velocity>();
  const auto& m = conserved_mass(s);
  double k = 0.0;
  for (int j = 0; j < s.particles.real_count(); ++j) k += 0.5 * m[j] * v[j].squaredNorm();
  return k;
}

/// Lines for the plan print: each round body's particle volume over its exact shape's
/// (`built`: the state's bodies, with the particles the builder placed).
template <class Bodies>
std::string bodies_note(const Scene& scene, const Bodies& built) {
  std::ostringstream out;
  for (std::size_t i = 0; i < scene.bodies.size(); ++i) {
    const BodySpec& b = scene.bodies[i];
    if (b.shape != BodySpec::Shape::Box || b.is_annulus())
      out << "body '" << b.name << "': " << built[i].particle_count << " particles on a cubic-cell lattice, volume "
          << std::setprecision(5) << b.volume_ratio(built[i].particle_count, scene.dimension)
          << " x the exact shape's (staircase surface)\n";
    if (!b.cuts.empty())
      out << "body '" << b.name << "': cut by " << b.cuts.size() << " symmetry plane(s), 1/" << (1 << b.cuts.size())
          << " of it built: its masses, energies and forces are that part's\n";
  }
  return out.str();
}

/// v with 10 significant digits, as printf's %.10g (and an ostream at setprecision(10))
/// writes it; std::to_chars builds no stream: a history row of 21 numbers took ~30 us.
std::string csv_number(double v) {
  char digits[32];
  const auto [end, error] = std::to_chars(digits, digits + sizeof(digits), v, std::chars_format::general, 10);
  if (error != std::errc()) throw std::runtime_error("csv_number: no room for a number");
  return std::string(digits, end);
}

/// A mechanics or coupled scene in D dimensions (plane strain and axisymmetric are 2).
template <int D>
int run_mechanics_scene(const Scene& scene, const RunOptions& opt) {
  MechanicsState<D> state;
  std::vector<MechanicsStep<D>> plan;
  std::vector<int> probe_ids;
  std::unique_ptr<ThermalCoupling<D>> coupling;
  CouplingSchedule schedule;
  const bool coupled = scene.physics == Physics::ThermoMechanical;
  std::vector<PhaseSpec> phases = scene.coupling.phases;
  if (phases.empty()) phases.push_back(PhaseSpec{"mechanics", scene.end_time, true, 0.0, 0.0, 0});
  try {
    build_mechanics_state(scene, state);
    probe_ids = locate_probes(scene, state);
    plan = build_mechanics_plan(state);
    if (coupled) {
      schedule = plan_coupling(scene, state);
      coupling = make_coupling(scene, state, schedule);
      coupling->add_steps(plan);
      std::set<Field> initial = mechanics_initial_fields();
      validate_plan(plan, initial, [&](Field f) { return state.particles.has(f); });
    }
    // The complete plan's runs of row-local steps, each as one sweep of the rows (the
    // same results; each row's fields read from memory once per sweep, not once per step).
    plan = fuse_row_steps(std::move(plan));
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  const int threads = omp_get_max_threads();

  namespace fs = std::filesystem;
  std::error_code ec;
  // A restart continues the run in its own folder from its checkpoint; a fresh run
  // creates the folder and claims its outputs.
  RunResume resume;
  long restart_step = -1;
  const std::string fingerprint = scene_fingerprint(read_file_text(opt.scene_path), opt.overrides);
  const std::string checkpoint_path = opt.out_dir + "/checkpoint.bin";
  if (opt.restart) {
    try {
      read_checkpoint(checkpoint_path, fingerprint, resume, state, coupling.get());
      restart_step = state.step;
    } catch (const ConfigError& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 2;
    }
  } else {
    fs::create_directories(opt.out_dir, ec);
    if (ec) {
      std::cerr << "error: cannot create output folder " << opt.out_dir << ": " << ec.message() << "\n";
      return 1;
    }
    claim_run_outputs(opt.out_dir);
    fs::remove(checkpoint_path, ec);
  }
  if (!opt.quiet) {
    std::cout << "thermosph " << THERMOSPH_VERSION << ": scene '" << scene.name << "' (" << scene.file << "), "
              << state.particles.real_count() << " particles, " << geometry_label(state.options.geometry) << ", "
              << (coupled ? "thermo-mechanical" : "mechanics only (isothermal, no thermal solver)") << ", " << threads
              << " thread(s); waits: " << wait_policy_report() << "\n"
              << bodies_note(scene, state.bodies) << "plan of one mechanical step:\n"
              << describe_plan(plan);
    const ArtificialStress& as = state.options.artificial_stress;
    std::cout << "artificial stress: " << (as.epsilon > 0.0 ? "epsilon " + csv_number(as.epsilon) : std::string("off"))
              << " (" << (as.reason.empty() ? "set by the program" : as.reason) << ")\n";
    if (coupled) {
      std::cout << "coupling interval " << schedule.interval << " s: " << schedule.interval_reason << "\n";
      std::cout << "heat solver: " << heat_solver_name(scene.thermal.solver) << " (" << scene.thermal.solver_reason
                << ")\n";
      for (std::size_t i = 0; i < phases.size(); ++i)
        std::cout << "phase " << i + 1 << " '" << phases[i].name << "' to t = " << phases[i].end_time
                  << " s: " << (phases[i].mechanics ? "mechanics, " : "") << schedule.reason[i]
                  << (phases[i].kinetic_fraction > 0 ? ", ends early when kinetic energy < " +
                                                           csv_number(phases[i].kinetic_fraction) + " x initial"
                                                     : "")
                  << "\n";
    }
  }

  VtkSeries vtk =
      opt.restart ? VtkSeries(opt.out_dir, "particles", resume.vtk_entries) : VtkSeries(opt.out_dir, "particles");
  if (scene.output.vtk) vtk.set_revolved_copies(scene.output.revolved_copies);
  const bool has_temperature = state.particles.has(Field::Temperature);
  std::ostringstream history, energy;
  if (opt.restart) {
    history << resume.history;
    energy << resume.energy;
  } else {
    history << "time";
    for (const auto& p : scene.probes) {
      for (const char* quantity : {"_", "_u"})  // position, then displacement, per axis
        for (int d = 0; d < D; ++d) history << ',' << p.name << quantity << "xyz"[d];
      history << ',' << p.name << "_eps_p";
      if (has_temperature) history << ',' << p.name << "_temperature";
    }
    if (coupled) history << ",max_temperature";
    history << '\n';
    energy << "time,step,kinetic,internal,plastic_dissipation,viscous_dissipation,wall_work,total,relative_drift,"
              "viscous_fraction,artificial_stress_work";
    if (coupled) energy << ",thermal,cold_work,surface_heat,surface_power";
    energy << '\n';
  }

  struct Hottest {
    double temperature = -1.0, time = 0.0;
    int id = -1;
    Vec<D> position = Vec<D>::Zero();
  } hottest;
  // [T, t, id, x, y(, z)]: the checkpoint's record of the hottest particle so far.
  auto hottest_row = [&] {
    nlohmann::json row = {hottest.temperature, hottest.time, hottest.id};
    for (int d = 0; d < D; ++d) row.push_back(hottest.position[d]);
    return row;
  };
  auto track_hottest = [&] {
    if (!has_temperature) return;
    const auto& t = state.particles.template get<Field::Temperature>();
    const auto& x = state.particles.template get<Field::Position>();
    const auto& id = state.particles.template get<Field::ParticleId>();
    for (int j = 0; j < state.particles.real_count(); ++j)
      if (t[j] > hottest.temperature) hottest = {t[j], state.time, id[j], x[j]};
  };
  // Melting: T >= the strength law's melting point leaves no deviatoric strength
  // (radial_return); said once in the log, counted in summary.json.
  int melted_max = 0;
  bool melt_reported = false;
  auto report_melting = [&] {
    const auto& t = state.particles.template get<Field::Temperature>();
    const auto& body = state.particles.template get<Field::BodyId>();
    const auto& id = state.particles.template get<Field::ParticleId>();
    int count = 0, first = -1;
    for (int j = 0; j < state.particles.real_count(); ++j) {
      if (state.materials[state.bodies[body[j]].material].melted_at(t[j])) {
        if (first < 0) first = j;
        ++count;
      }
    }
    melted_max = std::max(melted_max, count);
    if (count > 0 && !melt_reported) {
      melt_reported = true;
      std::cerr << "\nnote: at t = " << state.time << " s, " << count
                << " particle(s) reached the melting point (first: id " << id[first] << " of body '"
                << state.bodies[body[first]].name << "', T = " << t[first]
                << " K): no deviatoric strength where T >= T_melt (counted in summary.json)\n";
    }
  };
  double max_drift = 0.0;
  // Wall contact, read from the wall force F = dP/dt, P the bodies' total momentum along
  // the first rigid wall's normal (forces between bodies cancel in P: what is left is the
  // net push of the rigid walls, what a load cell in the anvil measures). Contact starts
  // at the first step whose impulse exceeds 1e-9 of sum m |v| (above the sum's round-off)
  // and ends at the last step whose |F| exceeds 1% of the peak (-1: never; an end at the
  // run's last step means still in contact).
  const Wall<D>* anvil = nullptr;
  for (const auto& w : state.walls)
    if (!w.symmetry && !anvil) anvil = &w;
  double contact_start = -1.0, contact_end = -1.0, peak_wall_force = 0.0, momentum_prev = 0.0, time_prev = -1.0;
  auto track_wall_contact = [&] {
    if (!anvil) return;
    const auto& v = state.particles.template get<Field::Velocity>();
    const auto& m = conserved_mass(state);
    const int n = state.particles.real_count();
    const Vec<D> normal = anvil->normal;
    // Every step, so: P . n on the team in a fixed order (fixed_order_sums: the same on
    // any thread count), and in the same pass sum m |v| (a square root per particle) only
    // until the contact has started, the one thing it is for. Serial as one sum and with
    // the scale every step this took 2% of bar_wall's run; serial in four partial sums, its
    // reads of the worker's rows slowed the worker's next kick (two_bars, 2 threads: ~1.5
    // ns per particle-step).
    const bool want_scale = contact_start < 0.0;
    const auto sums = fixed_order_sums<2>(n, streaming_parallel_min(), [&](int j, double* sum) {
      sum[0] += m[j] * v[j].dot(normal);
      if (want_scale) sum[1] += m[j] * v[j].norm();
    });
    const double momentum = sums[0], scale = sums[1];
    if (time_prev >= 0.0 && state.time > time_prev) {
      const double impulse = std::abs(momentum - momentum_prev);
      const double force = impulse / (state.time - time_prev);
      peak_wall_force = std::max(peak_wall_force, force);
      if (impulse > 1e-9 * scale && contact_start < 0.0) contact_start = time_prev;
      if (force > 0.01 * peak_wall_force) contact_end = state.time;
    }
    momentum_prev = momentum;
    time_prev = state.time;
  };
  double last_record_time = -1.0;
  auto record = [&] {
    if (state.time == last_record_time) return;  // one row per time
    last_record_time = state.time;
    const auto& x = state.particles.template get<Field::Position>();
    const auto& x0 = state.particles.template get<Field::ReferencePosition>();
    const auto& eps = state.particles.template get<Field::EffectivePlasticStrain>();
    history << csv_number(state.time);
    for (int pid : probe_ids) {
      const int j = state.index_of_id[pid];
      for (int d = 0; d < D; ++d) history << ',' << csv_number(x[j][d]);
      for (int d = 0; d < D; ++d) history << ',' << csv_number(x[j][d] - x0[j][d]);
      history << ',' << csv_number(eps[j]);
      if (has_temperature) history << ',' << csv_number(state.particles.template get<Field::Temperature>()[j]);
    }
    track_hottest();
    if (coupled) report_melting();
    if (coupled) {
      const auto& t = state.particles.template get<Field::Temperature>();
      history << ',' << csv_number(*std::max_element(t.begin(), t.begin() + state.particles.real_count()));
    }
    history << '\n';
    const EnergyReport r = energy_report(state);
    max_drift = std::max(max_drift, std::abs(r.drift));
    energy << csv_number(state.time) << ',' << state.step << ',' << csv_number(r.kinetic) << ','
           << csv_number(r.internal) << ',' << csv_number(r.plastic) << ',' << csv_number(r.viscous) << ','
           << csv_number(r.wall_work) << ',' << csv_number(r.total) << ',' << csv_number(r.drift) << ','
           << csv_number(r.viscous_fraction) << ',' << csv_number(r.artificial_stress_work);
    if (coupled) {
      const HeatLedger l = coupling->ledger();
      energy << ',' << csv_number(l.thermal) << ',' << csv_number(l.cold_work) << ',' << csv_number(l.surface_heat)
             << ',' << csv_number(coupling->boundary_power());
    }
    energy << '\n';
    // An energy balance that drifts past the limit is an instability the per-particle
    // health check cannot see (every value finite, no density collapse): stop, naming
    // the fastest particle, with this row written so energy.csv shows the drift.
    if (std::abs(r.drift) > state.options.max_energy_drift) {
      const auto& v = state.particles.template get<Field::Velocity>();
      const auto& id = state.particles.template get<Field::ParticleId>();
      int fastest = 0;
      for (int j = 1; j < state.particles.real_count(); ++j)
        if (v[j].squaredNorm() > v[fastest].squaredNorm()) fastest = j;
      std::ostringstream msg;
      msg << "unstable at step " << state.step << ", t = " << state.time << " s: the energy balance drifted by "
          << 100.0 * r.drift
          << "% of the initial energy (limit mechanics.max_energy_drift = " << state.options.max_energy_drift
          << "); fastest particle id " << id[fastest] << " at x = " << x[fastest].transpose()
          << " m, |v| = " << v[fastest].norm() << " m/s";
      throw InstabilityError(msg.str(), state.step, state.time, id[fastest]);
    }
  };
  // The tables and the ParaView index are files rewritten whole (atomically: a new file
  // renamed over the old, which on ext4 also flushes it to disk). During the run they are
  // rewritten with a snapshot at most once a second of wall time, and always at the end,
  // a stop or a failure (flush_outputs): written after every snapshot they took 0.6 ms of
  // each (perf, two_bars writing every 0.05 us: renames 6% of the run). Every snapshot
  // file is complete when written; one not yet in the index is listed by the next flush.
  const auto flush_period = std::chrono::seconds(1);
  auto outputs_written = Clock::now() - flush_period;  // the first snapshot flushes at once
  auto flush_tables = [&] {
    write_file_atomic(opt.out_dir + "/history.csv", history.str());
    write_file_atomic(opt.out_dir + "/energy.csv", energy.str());
  };
  auto flush_outputs = [&] {
    flush_tables();  // first: on a failure path an index that cannot be written must not cost the tables
    vtk.flush();
    outputs_written = Clock::now();
  };
  vtk.set_index_deferred(true);
  double last_snapshot_time = 0.0;
  auto snapshot = [&] {
    if (scene.output.vtk) vtk.write(state.particles, state.time);
    last_snapshot_time = state.time;
    if (Clock::now() - outputs_written >= flush_period) flush_outputs();
  };

  std::vector<double> step_seconds(plan.size(), 0.0);
  const auto wall_start = Clock::now();
  std::string status = "completed", message;
  int exit_code = 0;
  Progress progress(scene.end_time, !opt.quiet);
  nlohmann::json phase_log = nlohmann::json::array();
  double cooling_seconds = 0.0;
  double kinetic0 = 0.0;
  std::size_t first_phase = 0;
  // Checkpoint: the full state at a step boundary, and the runner's schedule.
  auto save_checkpoint = [&](std::size_t ph, double t_start, double next_snapshot, double next_record) {
    RunResume r;
    r.phase = static_cast<int>(ph);
    r.phase_start = t_start;
    r.next_snapshot = next_snapshot;
    r.next_record = next_record;
    r.last_snapshot_time = last_snapshot_time;
    r.last_record_time = last_record_time;
    r.kinetic0 = kinetic0;
    r.vtk_entries = vtk.entries();
    r.history = history.str();
    r.energy = energy.str();
    nlohmann::json extra = {{"hottest", hottest_row()},
                            {"max_drift", max_drift},
                            {"contact", {contact_start, contact_end, peak_wall_force, momentum_prev, time_prev}},
                            {"melted_max", melted_max},
                            {"melt_reported", melt_reported},
                            {"phase_log", phase_log},
                            {"cooling_seconds", cooling_seconds}};
    r.extra = extra.dump();
    write_checkpoint(checkpoint_path, fingerprint, r, state, coupling.get());
  };
  const double checkpoint_interval = scene.output.checkpoint_interval;
  double next_checkpoint = std::numeric_limits<double>::infinity();
  auto checkpoint_on_schedule = [&](std::size_t ph, double t_start, double next_snapshot, double next_record) {
    save_checkpoint(ph, t_start, next_snapshot, next_record);
    while (next_checkpoint <= state.time * (1.0 + 1e-12)) next_checkpoint += checkpoint_interval;
  };
  try {
    if (!opt.restart) {
      initialise_mechanics(state);
      track_wall_contact();
      if (coupling) coupling->start();
      kinetic0 = kinetic_energy(state);
      record();
      snapshot();
    } else {
      const auto extra = nlohmann::json::parse(resume.extra);
      const auto& h = extra["hottest"];
      if (h.size() != 3 + D)
        throw std::runtime_error("checkpoint " + checkpoint_path + ": its hottest-particle record has " +
                                 std::to_string(h.size()) + " entries, expected " + std::to_string(3 + D));
      hottest = {h[0].get<double>(), h[1].get<double>(), h[2].get<int>(), Vec<D>::Zero()};
      for (int d = 0; d < D; ++d) hottest.position[d] = h[3 + d].get<double>();
      max_drift = extra["max_drift"].get<double>();
      if (!extra.contains("contact") || extra["contact"].size() != 5)
        throw std::runtime_error("checkpoint " + checkpoint_path +
                                 " has no wall-contact record (written by another version)");
      contact_start = extra["contact"][0].get<double>();
      contact_end = extra["contact"][1].get<double>();
      peak_wall_force = extra["contact"][2].get<double>();
      momentum_prev = extra["contact"][3].get<double>();
      time_prev = extra["contact"][4].get<double>();
      melted_max = extra["melted_max"].get<int>();
      melt_reported = extra["melt_reported"].get<bool>();
      phase_log = extra["phase_log"];
      cooling_seconds = extra["cooling_seconds"].get<double>();
      kinetic0 = resume.kinetic0;
      last_snapshot_time = resume.last_snapshot_time;
      last_record_time = resume.last_record_time;
      first_phase = static_cast<std::size_t>(resume.phase);
      if (!opt.quiet)
        std::cout << "restarted from " << checkpoint_path << " at step " << state.step << ", t = " << state.time
                  << " s\n";
    }
    if (checkpoint_interval > 0.0)
      next_checkpoint = (std::floor(state.time / checkpoint_interval * (1.0 + 1e-9)) + 1.0) * checkpoint_interval;
    for (std::size_t ph = first_phase; ph < phases.size(); ++ph) {
      const PhaseSpec& phase = phases[ph];
      const auto phase_start = Clock::now();
      const bool resumed_phase = opt.restart && ph == first_phase;
      const double t_start = resumed_phase ? resume.phase_start : state.time;
      // Snapshot interval: the phase's own, else output.interval, else 1/20 of the
      // phase; snapshots land on its multiples (never before the phase's start).
      const double out_interval = phase.output_interval > 0   ? phase.output_interval
                                  : scene.output.interval > 0 ? scene.output.interval
                                                              : (phase.end_time - t_start) / 20.0;
      double next_snapshot = resumed_phase ? resume.next_snapshot
                                           : (std::floor(t_start / out_interval * (1.0 + 1e-9)) + 1.0) * out_interval;
      double next_record = resumed_phase ? resume.next_record : state.time + scene.output.history_interval;
      const double end = phase.end_time;
      std::string ended = "end_time";
      if (coupling && !resumed_phase) {
        coupling->set_conduction(schedule.conduct[ph]);
        coupling->set_clock(state.time);
      }
      if (phase.mechanics) {
        while (state.time < end * (1.0 - 1e-12)) {
          if (state.step >= scene.max_steps) {
            status = "stopped at max_steps";
            save_checkpoint(ph, t_start, next_snapshot, next_record);
            break;
          }
          // Land exactly on the end time (the leapfrog accepts a variable dt).
          if (state.time + state.dt > end) state.dt = end - state.time;
          for (std::size_t i = 0; i < plan.size(); ++i) {
            const auto t0 = Clock::now();
            plan[i].run(state);
            step_seconds[i] += std::chrono::duration<double>(Clock::now() - t0).count();
          }
          track_wall_contact();
          const bool record_now =
              scene.output.history_interval > 0.0 ? state.time >= next_record * (1.0 - 1e-12) : state.step % 10 == 0;
          if (record_now) {
            record();
            if (scene.output.history_interval > 0.0)
              while (next_record <= state.time * (1.0 + 1e-12)) next_record += scene.output.history_interval;
          }
          if (state.time >= next_snapshot * (1.0 - 1e-9)) {
            snapshot();
            while (next_snapshot <= state.time * (1.0 + 1e-9)) next_snapshot += out_interval;
          }
          progress.update(state.time, state.step);
          if (state.time >= next_checkpoint * (1.0 - 1e-12))
            checkpoint_on_schedule(ph, t_start, next_snapshot, next_record);
          if (interrupt_signal()) {
            status = "interrupted";
            save_checkpoint(ph, t_start, next_snapshot, next_record);
            break;
          }
          if (phase.kinetic_fraction > 0.0 && state.step % 10 == 0 &&
              kinetic_energy(state) < phase.kinetic_fraction * kinetic0) {
            ended = "kinetic energy below " + csv_number(phase.kinetic_fraction) + " x initial";
            if (!opt.quiet)
              std::cerr << "\nphase '" << phase.name << "' ends at t = " << state.time << " s: " << ended << "\n";
            break;
          }
        }
        // Bring conduction up to the phase's end so the next phase starts in step.
        if (coupling && coupling->conducting()) coupling->conduct_to(state.time);
        record();  // the state at the phase's end (a no-op if just recorded)
      } else {
        // Cooling: particles keep their deformed positions; only conduction and
        // surface exchange run, with CVODE choosing its own (large) steps.
        const auto cool_start = Clock::now();
        // The motion left at the switch is taken out of the mechanics and booked as
        // such (energy ledger: frozen_kinetic), not lost from the balance.
        state.energy.frozen_kinetic += kinetic_energy(state);
        auto& v = state.particles.template get<Field::Velocity>();
        for (int j = 0; j < state.particles.real_count(); ++j) v[j].setZero();
        // History rows at 10 per decade of the time since the phase began (from 1e-5
        // of its length), besides the snapshots: cooling spans decades.
        const double span = end - t_start;
        double next_history = t_start + 1e-5 * span;
        while (state.time < end * (1.0 - 1e-12)) {
          const double target = std::max(state.time, std::min({end, next_snapshot, next_history}));
          coupling->conduct_to(target);
          state.time = target;
          record();
          while (next_history <= state.time * (1.0 + 1e-12))
            next_history = t_start + (next_history - t_start) * std::pow(10.0, 0.1);
          if (state.time >= next_snapshot * (1.0 - 1e-9)) {
            snapshot();
            while (next_snapshot <= state.time * (1.0 + 1e-9)) next_snapshot += out_interval;
          }
          progress.update(state.time, state.step);
          if (state.time >= next_checkpoint * (1.0 - 1e-12) && state.time < end * (1.0 - 1e-12)) {
            // CVODE's history is not in the checkpoint: the running integrator restarts
            // here as a restarted run will, so both continue bit for bit alike.
            coupling->restart_integrator();
            checkpoint_on_schedule(ph, t_start, next_snapshot, next_record);
          }
          if (interrupt_signal()) {
            status = "interrupted";
            // A restart from here restarts CVODE: within its tolerance of the
            // uninterrupted run, not bit for bit.
            save_checkpoint(ph, t_start, next_snapshot, next_record);
            break;
          }
        }
        cooling_seconds += std::chrono::duration<double>(Clock::now() - cool_start).count();
      }
      // The state at a phase switch is a snapshot of its own (the last phase's end
      // is written below).
      if (ph + 1 < phases.size() && state.time > last_snapshot_time * (1.0 + 1e-9)) snapshot();
      phase_log.push_back({{"name", phase.name},
                           {"mechanics", phase.mechanics},
                           {"conduction", coupling ? static_cast<bool>(schedule.conduct[ph]) : false},
                           {"start_s", t_start},
                           {"end_s", state.time},
                           {"ended_by", ended},
                           {"wall_time_s", std::chrono::duration<double>(Clock::now() - phase_start).count()}});
      if (status != "completed") break;
    }
    progress.update(state.time, state.step, true);
    record();
    if (state.time > last_snapshot_time * (1.0 + 1e-9)) snapshot();  // the end, unless just written
    flush_outputs();
  } catch (const InstabilityError& e) {
    progress.done();
    status = "unstable";
    message = e.what();
    std::cerr << "error: " << e.what() << "\n"
              << "the last good output is kept in " << opt.out_dir << " (" << vtk.snapshots() << " snapshots)\n";
    flush_outputs();
    exit_code = 3;
  } catch (const SolverError& e) {
    progress.done();
    status = "solver failed";
    message = e.what();
    std::cerr << "error: " << e.what() << "\n"
              << "the last good output is kept in " << opt.out_dir << " (" << vtk.snapshots() << " snapshots)\n";
    try {
      flush_outputs();
    } catch (const std::exception&) {
    }
    exit_code = 4;
  } catch (const std::exception& e) {
    // Anything else (a VTK write that failed, a full disk, particles spread too far
    // for the neighbour grid): report it, keep what was written, exit 1.
    progress.done();
    status = "failed";
    message = e.what();
    std::cerr << "error: at step " << state.step << ", t = " << state.time << " s: " << e.what() << "\n"
              << "the output written so far is kept in " << opt.out_dir << "\n";
    try {
      flush_outputs();
    } catch (const std::exception&) {
      // the same failure (e.g. a full disk) may stop this too; the message above stands
    }
    exit_code = 1;
  }
  progress.done();
  const double wall = std::chrono::duration<double>(Clock::now() - wall_start).count();

  const bool axisymmetric = state.options.geometry == Geometry::Axisymmetric;
  // Energies and forces of the whole body (axisymmetric, 3D) or per unit depth (plane strain).
  const bool whole_body = axisymmetric || D == 3;
  const std::string model = D == 3         ? (coupled ? "3D, thermo-mechanical" : "3D")
                            : axisymmetric ? "2D axisymmetric (r, z); energies and forces of the whole body"
                                           : (coupled ? "2D plane strain, thermo-mechanical" : "2D plane strain");
  nlohmann::json summary = summary_header(scene, opt, status, message, model);
  summary["geometry"] = geometry_name(state.options.geometry);
  // A revolved half or quarter: masses, energies and forces below are that part's.
  if (scene.revolved)
    summary["revolve"] = scene.revolve == Scene::Revolve::Full   ? "full"
                         : scene.revolve == Scene::Revolve::Half ? "half"
                                                                 : "quarter";
  summary["artificial_stress_epsilon"] = state.options.artificial_stress.epsilon;
  if (opt.restart) summary["restarted_from"] = {{"file", checkpoint_path}, {"step", restart_step}};
  if (checkpoint_interval > 0.0 || fs::exists(checkpoint_path)) summary["checkpoint"] = checkpoint_path;
  summary["particles"] = state.particles.real_count();
  summary["steps"] = state.step;
  summary["simulated_time_s"] = state.time;
  summary["wall_time_s"] = wall;
  summary["particle_steps_per_second"] =
      wall - cooling_seconds > 0
          ? state.particles.real_count() * static_cast<double>(state.step) / (wall - cooling_seconds)
          : 0.0;
  summary["threads"] = threads;
  summary["thread_waits"] = wait_policy_report();
  summary["neighbour_rebuilds"] = state.rebuilds;
  summary["last_dt_s"] = state.dt;
  double max_eps = 0.0;
  nlohmann::json bodies = nlohmann::json::array();
  for (int b = 0; b < static_cast<int>(state.bodies.size()); ++b) {
    const BodyShape shape = measure_body(state, b);
    max_eps = std::max(max_eps, shape.max_plastic_strain);
    bodies.push_back(
        {{"name", state.bodies[b].name},
         {"final_length_m", shape.length},
         {"impact_face_width_m", shape.face_width},
         {"outline_length_m", shape.outline_length > 0.0 ? nlohmann::json(shape.outline_length) : nlohmann::json()},
         {"outline_face_width_m",
          shape.outline_face_width > 0.0 ? nlohmann::json(shape.outline_face_width) : nlohmann::json()},
         {"max_effective_plastic_strain", shape.max_plastic_strain},
         {"max_effective_plastic_strain_position_m", shape.max_plastic_strain_position},
         {"volume_ratio", scene.bodies[b].volume_ratio(state.bodies[b].particle_count, scene.dimension)}});
    // Axisymmetric: a body built from the axis (its lattice starts at r = 0, and the
    // axis mirror keeps it there) has its face width as a radius.
    // 3D: the face width is the mean of the two widths across the impact axis (a round
    // bar's diameter; both in the body's "impact_face_widths_m").
    if (axisymmetric && scene.bodies[b].min[0] == 0.0) {
      bodies.back()["impact_face_diameter_m"] = 2.0 * shape.face_width;
      bodies.back()["outline_face_diameter_m"] =
          shape.outline_face_width > 0.0 ? nlohmann::json(2.0 * shape.outline_face_width) : nlohmann::json();
    }
    if (D == 3) {
      bodies.back()["impact_face_widths_m"] = shape.face_widths;
      bodies.back()["outline_face_widths_m"] = shape.outline_face_widths;
      if (scene.bodies[b].shape == BodySpec::Shape::Cylinder) {
        bodies.back()["impact_face_diameter_m"] = shape.face_width;
        bodies.back()["outline_face_diameter_m"] =
            shape.outline_face_width > 0.0 ? nlohmann::json(shape.outline_face_width) : nlohmann::json();
      }
    }
  }
  summary["bodies"] = bodies;
  if (anvil) {
    const bool ended = contact_end >= 0.0 && contact_end < state.time;
    summary["wall_contact"] = {
        {"wall", anvil->name},
        {"start_s", contact_start >= 0.0 ? nlohmann::json(contact_start) : nlohmann::json()},
        {"end_s", ended ? nlohmann::json(contact_end) : nlohmann::json()},
        {"duration_s", ended && contact_start >= 0.0 ? nlohmann::json(contact_end - contact_start) : nlohmann::json()},
        {whole_body ? "peak_force_N" : "peak_force_N_per_m", peak_wall_force},
        {"definition", "wall force dP/dt above 1% of its peak"}};
  }
  // A total-Lagrangian rigid ghost wall: when its images let the bodies go (lift-off).
  if (const auto& mirror = state.reference.mirror; !mirror.particle.empty()) {
    int engaged = 0;
    for (auto e : mirror.engaged) engaged += e;
    summary["mirror_contact"] = {
        {"contacts", mirror.particle.size()},
        {"engaged_at_end", engaged},
        {"releases", mirror.releases},
        {"engagements", mirror.engagements},
        {"last_release_s",
         mirror.last_release_time >= 0.0 ? nlohmann::json(mirror.last_release_time) : nlohmann::json()},
        {"definition",
         std::any_of(state.walls.begin(), state.walls.end(), [](const auto& w) { return w.local_release; })
             ? "release = local: a face column lets go where its images' push turns into a pull "
               "while it moves away"
             : "a body lets go of the wall when its images' net push turns into a pull while it moves "
               "away"}};
  }
  nlohmann::json timing = nlohmann::json::array();
  for (std::size_t i = 0; i < plan.size(); ++i)
    timing.push_back({{"step", plan[i].name}, {"seconds", step_seconds[i]}});
  summary["plan_timing"] = timing;
  summary["max_effective_plastic_strain"] = max_eps;
  summary["max_abs_energy_drift"] = max_drift;
  const EnergyReport r = energy_report(state);
  const std::string energy_unit = whole_body ? "_J" : "_J_per_m";  // the whole body's, or per unit depth
  summary["energy" + energy_unit] = {{"kinetic", r.kinetic},
                                     {"internal", r.internal},
                                     {"plastic_dissipation", r.plastic},
                                     {"viscous_dissipation", r.viscous},
                                     {"viscous_fraction_of_initial", r.viscous_fraction},
                                     {"artificial_stress_work", r.artificial_stress_work},
                                     {"artificial_stress_fraction_of_initial", r.artificial_stress_fraction},
                                     {"hourglass_work", r.hourglass_work},
                                     {"contact_energy", r.contact},  // stored in the TL contact between bodies
                                     {"hourglass_fraction_of_initial", r.hourglass_fraction},
                                     {"wall_work", r.wall_work},
                                     {"heat_exchanged", r.heat_exchanged},
                                     {"frozen_kinetic", r.frozen_kinetic},
                                     {"total", r.total},
                                     {"initial_total", state.energy.initial_total},
                                     {"relative_drift", r.drift}};
  if (coupled) {
    const HeatLedger l = coupling->ledger();
    const HeatSolverStats st = coupling->solver_stats();
    int melted = 0;
    const auto& t = state.particles.template get<Field::Temperature>();
    const auto& body = state.particles.template get<Field::BodyId>();
    for (int j = 0; j < state.particles.real_count(); ++j) {
      if (state.materials[state.bodies[body[j]].material].melted_at(t[j])) ++melted;
    }
    summary["phases"] = phase_log;
    summary["thermal"] = {
        {"max_temperature_K", hottest.temperature},
        {"max_temperature_time_s", hottest.time},
        {"max_temperature_particle_id", hottest.id},
        {"max_temperature_position_m", std::vector<double>(hottest.position.data(), hottest.position.data() + D)},
        {"final_max_temperature_K", *std::max_element(t.begin(), t.begin() + state.particles.real_count())},
        {std::string("thermal_energy") + energy_unit, l.thermal},
        {std::string("stored_cold_work") + energy_unit, l.cold_work},
        {std::string("plastic_heat") + energy_unit, l.plastic_heat},
        {std::string("viscous_heat") + energy_unit, l.viscous_heat},
        {std::string("surface_heat") + energy_unit, l.surface_heat},
        {"melted_particles_at_end", melted},
        {"melted_particles_max", melted_max},
        {"coupling_interval_s", schedule.interval},
        {"conduction_intervals", l.conduction_intervals},
        {"cooling_wall_time_s", cooling_seconds}};
    summary["heat_solver"] = solver_summary(scene.thermal.solver, st);
    summary["heat_solver"]["choice"] = scene.thermal.solver_reason;
    summary["mechanics_clock"] = {{"steps", state.step}, {"last_dt_s", state.dt}};
  }
  if (exit_code == 0 && status == "interrupted") {
    exit_code = 128 + interrupt_signal();
    std::cerr << "\ninterrupted by signal " << interrupt_signal() << " at step " << state.step << ", t = " << state.time
              << " s: tables, snapshots and summary.json so far are kept\n";
  }
  if (exit_code == 0 && status == "stopped at max_steps") {
    exit_code = 5;
    std::cerr << "error: stopped at scene.max_steps = " << scene.max_steps << " steps, t = " << state.time << " s of "
              << scene.end_time << " s (not finished; the output so far is kept)\n";
  }
  if (!write_summary(opt.out_dir, summary) && exit_code == 0) exit_code = 1;
  if (!opt.quiet && exit_code == 0) {
    std::cout << "done: " << state.step << " steps, " << std::setprecision(4) << wall << " s wall, "
              << summary["particle_steps_per_second"].get<double>() << " particle-steps/s\n";
    if (coupled)
      std::cout << "hottest: " << hottest.temperature << " K at t = " << hottest.time << " s (particle id "
                << hottest.id << ")\n";
    if (scene.output.vtk) std::cout << "ParaView: open " << fs::absolute(vtk.pvd_path()).string() << "\n";
    if (!vtk.revolved_pvd_path().empty())
      std::cout << "ParaView, revolved into 3D: open " << fs::absolute(vtk.revolved_pvd_path()).string() << "\n";
    std::cout << "tables:   " << fs::absolute(opt.out_dir).string() << "/{history,energy}.csv, summary.json\n";
  }
  return exit_code;
}

}  // namespace

int run_scene(const RunOptions& opt) {
  // The thread count before anything runs on it (the scene's build too), and the step
  // passes' team started here, while the scene is read and built: at its first use, the
  // reference list inside the timed run, it paid its threads' creation (0.1-0.35 ms).
  if (opt.threads > 0) omp_set_num_threads(opt.threads);
  ThreadTeam::get();
  Scene scene;
  try {
    scene = load_scene(opt.scene_path, opt.overrides);
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  if (scene.physics == Physics::Thermal) return run_thermal_scene(scene, opt);
  return scene.dimension == 3 ? run_mechanics_scene<3>(scene, opt) : run_mechanics_scene<2>(scene, opt);
}

}  // namespace thermosph
