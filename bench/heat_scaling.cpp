// One heat-solver run for the scaling study (driven by bench/heat_scaling.py; not a
// test). Prints one JSON line: size, solver, wall times, CVODE and factorisation
// counts, peak memory, and the error against a saved reference field or the exact
// solution.
//
//   heat_scaling --scene cases/heat_plate.toml [--set k=v ...] --solver NAME
//                [--preconditioner jacobi|amg|none] [--rtol R] [--atol A]
//                [--save FILE] [--compare FILE] [--fraction F]
//   heat_scaling --cube N ...        3D: unit cube, N^3 particles, Dirichlet T = 0 on
//                                    all faces, T0 = sin(pi x) sin(pi y) sin(pi z),
//                                    alpha = 1, to t = 0.05; exact T0 e^{-3 pi^2 t}.
//
// --fraction F integrates only to F * end_time and reports the wall time scaled by
// 1/F (for the explicit method at sizes where the whole run would take hours; its
// cost per unit of simulated time is constant, so the scaling is exact up to noise).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "io/scene.hpp"
#include "io/scene_builder.hpp"
#include "sph/runtime_defaults.hpp"
#include "thermal/conduction_problem.hpp"

using namespace thermosph;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

long peak_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

ConductionProblem<3> unit_cube(int cells, std::vector<double>& t) {
  ConductionProblem<3> p;
  const double dx = 1.0 / cells, pi = std::numbers::pi;
  for (int k = 0; k < cells; ++k)
    for (int j = 0; j < cells; ++j)
      for (int i = 0; i < cells; ++i) {
        const Vec<3> x((i + 0.5) * dx, (j + 0.5) * dx, (k + 0.5) * dx);
        p.position.push_back(x);
        p.mass.push_back(dx * dx * dx);
        p.density.push_back(1.0);
        p.smoothing_length.push_back(1.3 * dx);
        p.conductivity.push_back(1.0);
        p.specific_heat.push_back(1.0);
        t.push_back(std::sin(pi * x[0]) * std::sin(pi * x[1]) * std::sin(pi * x[2]));
      }
  for (int a = 0; a < 3; ++a)
    for (double side : {0.0, 1.0}) {
      ThermalWall<3> w;
      w.point = Vec<3>::Zero();
      w.point[a] = side;
      w.normal = Vec<3>::Zero();
      w.normal[a] = side == 0.0 ? 1.0 : -1.0;
      w.temperature = 0.0;
      p.walls.push_back(w);
    }
  return p;
}

}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) {
  thermosph::apply_runtime_defaults(argv);  // what thermosph runs with (passive waits, huge pages)
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "heat_scaling: " << e.what() << "\n";
    return 1;
  }
}

int run(int argc, char** argv) {
  std::string scene_path, solver = "auto", preconditioner, save, compare;
  std::vector<std::string> overrides;
  double rtol = -1, atol = -1, fraction = 1.0;
  int cube = 0;
  for (int i = 1; i < argc; ++i) {
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(std::string("missing value after ") + argv[i]);
      return argv[++i];
    };
    const std::string a = argv[i];
    if (a == "--scene")
      scene_path = next();
    else if (a == "--set")
      overrides.push_back(next());
    else if (a == "--solver")
      solver = next();
    else if (a == "--preconditioner")
      preconditioner = next();
    else if (a == "--rtol")
      rtol = std::stod(next());
    else if (a == "--atol")
      atol = std::stod(next());
    else if (a == "--save")
      save = next();
    else if (a == "--compare")
      compare = next();
    else if (a == "--fraction")
      fraction = std::stod(next());
    else if (a == "--cube")
      cube = std::stoi(next());
    else {
      std::cerr << "heat_scaling: unknown argument " << a << "\n";
      return 2;
    }
  }
  // The scene parser validates solver names and tolerances like a user's scene.
  overrides.push_back("thermal.solver=" + solver);
  if (!preconditioner.empty()) overrides.push_back("thermal.preconditioner=" + preconditioner);
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", v);
    return std::string(text);
  };
  if (rtol > 0) overrides.push_back("thermal.relative_tolerance=" + number(rtol));
  if (atol > 0) overrides.push_back("thermal.absolute_tolerance=" + number(atol));
  const std::string solver_scene = cube ? std::string(THERMOSPH_SOURCE_DIR) + "/cases/heat_plate.toml" : scene_path;
  Scene scene = load_scene(solver_scene, overrides);

  const auto t_build = Clock::now();
  std::vector<double> t;
  ConductionProblem<2> plate;
  ConductionProblem<3> cube_problem;
  HeatSystem* system = nullptr;
  double end_time = scene.end_time, nonzeros = 0;
  if (cube) {
    cube_problem = unit_cube(cube, t);
    cube_problem.setup(t);
    system = &cube_problem;
    end_time = 0.05;
    nonzeros = static_cast<double>(cube_problem.op().matrix().nonZeros());
  } else {
    std::vector<int> body_of;
    build_conduction_problem(scene, plate, t, body_of);
    system = &plate;
    nonzeros = static_cast<double>(plate.op().matrix().nonZeros());
  }
  const double build_s = since(t_build);
  const ResolvedHeatSolver resolved =
      resolve_heat_solver(scene.thermal.solver, {system->size(), system->dimension(), false});
  const double t_end = fraction * end_time;

  const auto t_run = Clock::now();
  auto integrator = make_heat_integrator(*system, resolved.options, 0.0, t.data());
  integrator->advance_to(t_end, t.data());
  const double run_s = since(t_run);
  const HeatSolverStats st = integrator->stats();

  nlohmann::json out;
  out["particles"] = system->size();
  out["dimension"] = system->dimension();
  out["nonzeros"] = nonzeros;
  out["solver"] = integrator->name();
  out["reason"] = resolved.reason;
  out["relative_tolerance"] = resolved.options.relative_tolerance;
  out["absolute_tolerance"] = resolved.options.absolute_tolerance;
  out["end_time"] = t_end;
  out["fraction"] = fraction;
  out["build_s"] = build_s;
  out["run_s"] = run_s;
  out["run_full_s"] = run_s / fraction;
  out["steps"] = st.steps;
  out["linear_setups"] = st.linear_setups;
  out["linear_iterations"] = st.linear_iterations;
  out["nonlinear_iterations"] = st.nonlinear_iterations;
  out["rhs_evaluations"] = st.rhs_evaluations;
  out["error_test_failures"] = st.error_test_failures;
  out["nonlinear_convergence_failures"] = st.nonlinear_convergence_failures;
  out["factorisations"] = st.factorisations;
  out["factorisation_s"] = st.factorisation_seconds;
  out["retargets"] = st.retargets;
  out["retarget_s"] = st.retarget_seconds;
  out["preconditioner_solves"] = st.preconditioner_solves;
  out["preconditioner_s"] = st.preconditioner_seconds;
  out["peak_rss_mb"] = peak_rss_kb() / 1024.0;
  if (cube) {
    const double pi = std::numbers::pi, decay = std::exp(-3 * pi * pi * t_end);
    double worst = 0.0;
    for (int j = 0; j < system->size(); ++j) {
      const Vec<3>& x = cube_problem.position[j];
      worst = std::max(worst, std::abs(t[j] - decay * std::sin(pi * x[0]) * std::sin(pi * x[1]) * std::sin(pi * x[2])));
    }
    out["max_error_vs_exact"] = worst;
    out["amplitude"] = decay;
  }
  if (!save.empty()) {
    std::ofstream f(save, std::ios::binary);
    f.write(reinterpret_cast<const char*>(t.data()), static_cast<std::streamsize>(t.size() * sizeof(double)));
    if (!f) throw std::runtime_error("cannot write " + save);
  }
  if (!compare.empty() && fraction == 1.0) {
    std::vector<double> ref(t.size());
    std::ifstream f(compare, std::ios::binary);
    f.read(reinterpret_cast<char*>(ref.data()), static_cast<std::streamsize>(ref.size() * sizeof(double)));
    if (!f) throw std::runtime_error("cannot read " + compare + " (size mismatch?)");
    double worst = 0.0;
    for (std::size_t j = 0; j < t.size(); ++j) worst = std::max(worst, std::abs(t[j] - ref[j]));
    out["max_error_vs_reference_K"] = worst;
  }
  std::cout << out.dump() << std::endl;
  return 0;
}
