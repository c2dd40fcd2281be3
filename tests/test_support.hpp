#pragma once
// Helpers shared by the mechanics tests: build a state from scene text and step it.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "io/scene.hpp"
#include "io/scene_builder.hpp"
#include "mechanics/plan.hpp"

namespace thermosph::testing {

template <int D>
struct BasicSimulation {
  Scene scene;
  MechanicsState<D> state;
  std::vector<MechanicsStep<D>> plan;

  explicit BasicSimulation(const std::string& toml, const std::vector<std::string>& overrides = {}) {
    scene = parse_scene(toml, "test.toml", overrides);
    build_mechanics_state(scene, state);
    plan = build_mechanics_plan(state);
    initialise_mechanics(state);
  }
  void step() {
    for (auto& s : plan) s.run(state);
  }
  void run_until(double t) {
    while (state.time < t) step();
  }
  int row_of(int id) const { return state.index_of_id[id]; }
};
using Simulation = BasicSimulation<2>;
using Simulation3 = BasicSimulation<3>;

/// A thermo-mechanical scene assembled as the program assembles it: mechanics plan,
/// coupling schedule (conduction per the first phase), coupling steps.
template <int D>
struct BasicCoupledSimulation {
  Scene scene;
  MechanicsState<D> state;
  std::vector<MechanicsStep<D>> plan;
  CouplingSchedule schedule;
  std::unique_ptr<ThermalCoupling<D>> coupling;

  explicit BasicCoupledSimulation(const std::string& toml, const std::vector<std::string>& overrides = {}) {
    scene = parse_scene(toml, "test.toml", overrides);
    build_mechanics_state(scene, state);
    plan = build_mechanics_plan(state);
    schedule = plan_coupling(scene, state);
    coupling = make_coupling(scene, state, schedule);
    coupling->set_conduction(schedule.conduct.front());
    coupling->add_steps(plan);
    validate_plan(plan, mechanics_initial_fields(), [&](Field f) { return state.particles.has(f); });
    initialise_mechanics(state);
    coupling->start();
  }
  void step() {
    for (auto& s : plan) s.run(state);
  }
  int row_of(int id) const { return state.index_of_id[id]; }
  void run_until(double t) {
    while (state.time < t * (1.0 - 1e-12)) {
      if (state.time + state.dt > t) state.dt = t - state.time;
      step();
    }
  }
};
using CoupledSimulation = BasicCoupledSimulation<2>;
using CoupledSimulation3 = BasicCoupledSimulation<3>;

/// Kinetic energy and the elastic energy computed independently from the stress,
/// sum_j V_j (S:S/(4G) + p^2/(2K)) of the linear EOS, of a one-material state, J (per depth in 2D).
template <int D>
std::pair<double, double> kinetic_and_elastic_energy(const MechanicsState<D>& s) {
  const auto& p = s.particles;
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  const auto& S = p.template get<Field::DeviatoricStress>();
  const auto& pr = p.template get<Field::Pressure>();
  const Material& mat = s.materials[0];
  double kinetic = 0.0, elastic = 0.0;
  for (int j = 0; j < p.real_count(); ++j) {
    kinetic += 0.5 * m[j] * v[j].squaredNorm();
    elastic += m[j] / rho[j] *
               ((S[j].array() * S[j].array()).sum() / (4.0 * mat.shear_modulus()) +
                pr[j] * pr[j] / (2.0 * mat.bulk_modulus()));
  }
  return {kinetic, elastic};
}

/// An aluminium `[[material]]` named "al" (rho 2700, E 68.9 GPa, nu 0.33) with the given
/// yield stress and tangent modulus (Pa).
inline std::string aluminium(const std::string& yield_stress, const std::string& tangent_modulus) {
  return "\n[[material]]\nname = \"al\"\ndensity = 2700.0\nyoungs_modulus = 68.9e9\npoisson_ratio = 0.33\n"
         "yield_stress = " +
         yield_stress + "\ntangent_modulus = " + tangent_modulus + "\n";
}

/// An elastic aluminium-like material block (yield far above any stress reached).
inline std::string elastic_material() { return aluminium("1.0e12", "0.0"); }

/// The seed's bar_wall aluminium (Table 2): elastic-plastic, nearly perfectly plastic.
inline std::string seed_aluminium_material() { return aluminium("0.117e9", "0.0068e9"); }

// The seed's case-3.2 aluminium with thermal data; `extra` keys are appended to
// the material (e.g. expansion), `scene_extra` to the file; `wall` is the rigid wall at
// x = 0 (a ghost wall by default).
// `adiabatic`: coupling.conduction = "off" (then no conductivity is given: it
// would be refused as unused).
inline std::string coupled_bar(double speed, const std::string& material_extra = "",
                               const std::string& scene_extra = "", bool adiabatic = false,
                               const std::string& wall = "[[wall]]\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n") {
  const int nx = 50, ny = 10;
  return std::string(R"([scene]
physics = "thermomechanical"
end_time = 1e-5
)") + (adiabatic ? "[coupling]\nconduction = \"off\"\n" : "") +
         R"([thermal]
solver = "cvode_pcg"
relative_tolerance = 1e-8
absolute_tolerance = 1e-8
)" + seed_aluminium_material() +
         "specific_heat = 896.0\ntaylor_quinney = 0.9\n" + (adiabatic ? "" : "conductivity = 167.0\n") +
         material_extra +
         R"(
[[body]]
name = "bar"
material = "al"
min = [0.0, -0.001]
size = [0.01, 0.002]
cells = [)" +
         std::to_string(nx) + ", " + std::to_string(ny) + R"(]
velocity = [)" +
         std::to_string(speed) +
         R"(, 0.0]
temperature = 293.15
)" + wall +
         scene_extra;
}

/// The head of a steel cooling scene: `geometry`, `physics` ("thermomechanical" or
/// "thermal"), PCG at rtol 1e-6, and the steel "steel" (rho 7800, k 50 W/m/K,
/// c 500 J/kg/K, alpha 1.28e-5 m^2/s); thermomechanical: conduction on and the steel
/// elastic (E 200 GPa, nu 0.3). Bodies, walls and the convection condition follow.
inline std::string steel_scene_head(const std::string& geometry, const std::string& physics) {
  const bool coupled = physics == "thermomechanical";
  return "[scene]\ngeometry = \"" + geometry + "\"\nphysics = \"" + physics + R"("
end_time = 2.0
[thermal]
solver = "cvode_pcg"
relative_tolerance = 1e-6
absolute_tolerance = 1e-4
)" + (coupled ? "[coupling]\nconduction = \"on\"\n" : "") +
         "[[material]]\nname = \"steel\"\ndensity = 7800.0\n" +
         (coupled ? "youngs_modulus = 200.0e9\npoisson_ratio = 0.3\nyield_stress = 1.0e12\neos = \"linear\"\n" : "") +
         "conductivity = 50.0\nspecific_heat = 500.0\n";
}

/// The head of a conduction-only coupled scene (the Bessel cylinder, the heat ball).
inline std::string steel_cooling_scene(const std::string& geometry) {
  return steel_scene_head(geometry, "thermomechanical");
}

/// The head of a thermal-only cooling scene (scene.physics = "thermal").
inline std::string steel_thermal_scene(const std::string& geometry) { return steel_scene_head(geometry, "thermal"); }

/// A thermal-only scene parsed and built as the program builds it (its conduction
/// problem on fixed particles), advanced by the scene's heat solver.
template <int D>
struct ThermalProblem {
  Scene scene;
  ConductionProblem<D> problem;
  std::vector<double> temperature;
  std::vector<int> body_of;

  explicit ThermalProblem(const std::string& toml, const std::vector<std::string>& overrides = {}) {
    scene = parse_scene(toml, "test.toml", overrides);
    build_conduction_problem<D>(scene, problem, temperature, body_of);
  }
  /// From t = 0 to t (one integrator, CVODE's steps as accuracy allows).
  void run_to(double t) {
    auto integrator = make_heat_integrator(problem, scene.thermal.solver, 0.0, temperature.data());
    integrator->advance_to(t, temperature.data());
  }
};

/// The root of f in [lo, hi] (f(lo) and f(hi) of opposite signs) by 100 bisections:
/// the eigenvalues of the exact series solutions.
template <class F>
double bisect_root(F&& f, double lo, double hi) {
  for (int iteration = 0; iteration < 100; ++iteration) {
    const double mid = 0.5 * (lo + hi);
    (f(lo) * f(mid) <= 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

/// A temperature field against an exact one, K: RMS and worst error over the particles,
/// and the error of the heat-capacity-weighted mean (`mass(j)`: the mass the heat
/// content counts) against `exact_mean`.
struct CoolingResult {
  double rms = 0.0, worst = 0.0, mean_error = 0.0;
  int particles = 0;
};
template <class Exact, class Mass>
CoolingResult cooling_error(int n, const double* temperature, Exact&& exact_at, Mass&& mass, double exact_mean) {
  CoolingResult out;
  out.particles = n;
  double heat = 0.0, total = 0.0;
  for (int j = 0; j < n; ++j) {
    const double e = temperature[j] - exact_at(j);
    out.rms += e * e;
    out.worst = std::max(out.worst, std::abs(e));
    heat += mass(j) * temperature[j];
    total += mass(j);
  }
  out.rms = std::sqrt(out.rms / n);
  out.mean_error = heat / total - exact_mean;
  return out;
}

/// A symmetry plane through `point` with `normal` (TOML arrays, e.g. "[0.0, 1.0]").
inline std::string symmetry_wall(const std::string& point, const std::string& normal) {
  return "[[wall]]\nkind = \"symmetry\"\npoint = " + point + "\nnormal = " + normal + "\n";
}

/// The 10 x 2 mm bar (50 x 10 particles) of `material` ("al") moving at `speed` (m/s,
/// negative towards the ghost wall at x = 0), with `extra` scene text appended.
inline std::string bar_on_wall(double speed, const std::string& material, const std::string& extra = "",
                               bool wall = true);

/// The elastic 10 x 2 mm bar (50 x 10 particles) moving at `speed` (m/s, negative
/// towards the ghost wall at x = 0), with `extra` scene text appended.
inline std::string elastic_bar_on_wall(double speed, const std::string& extra = "", bool wall = true) {
  return bar_on_wall(speed, elastic_material(), extra, wall);
}

inline std::string bar_on_wall(double speed, const std::string& material, const std::string& extra, bool wall) {
  std::string scene = R"([scene]
end_time = 1e-5
[[body]]
name = "bar"
material = "al"
min = [0.0, -0.001]
size = [0.01, 0.002]
cells = [50, 10]
velocity = [)" + std::to_string(speed) +
                      R"(, 0.0]
)";
  if (wall) scene += "[[wall]]\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n";
  return scene + material + extra;
}

}  // namespace thermosph::testing
