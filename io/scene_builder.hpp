#pragma once
// Turns a parsed scene into the initial mechanics state (a thermal scene: its
// conduction problem, io/conduction_builder.cpp): particles on each body's
// lattice (cell centres), masses rho0 dx dy (3D: rho0 dx dy dz), h = h_factor times
// the cell's (dx dy)^(1/2) (3D: (dx dy dz)^(1/3)), probes, initial temperatures, and
// for coupled scenes the coupling and its schedule. D = scene.dimension.
#include <cmath>
#include <memory>
#include <string>

#include "coupling/thermal_coupling.hpp"
#include "io/scene.hpp"
#include "mechanics/state.hpp"
#include "thermal/conduction_problem.hpp"

namespace thermosph {

/// The smoothing length of a lattice particle: h_factor times the cell's side,
/// (dx dy)^(1/2) in 2D, (dx dy dz)^(1/3) in 3D (`cell`: BodySpec::cell_volume).
inline double lattice_smoothing_length(double h_factor, double cell, int dimension) {
  return h_factor * (dimension == 2 ? std::sqrt(cell) : std::cbrt(cell));
}

/// Fill `s` from `scene` (fields allocated for the scene's options).
template <int D>
void build_mechanics_state(const Scene& scene, MechanicsState<D>& s);

/// Particles, walls and boundary conditions of a thermal scene (D = scene.dimension:
/// plane 2D, axisymmetric (r, z) or 3D); throws ConfigError. `temperature` receives
/// the initial field, `body_of` each particle's body.
template <int D>
void build_conduction_problem(const Scene& scene, ConductionProblem<D>& problem, std::vector<double>& temperature,
                              std::vector<int>& body_of);

/// Initial temperature at x in body b: the body's, or the last [[initial_temperature]]
/// circle (sphere) containing x, K.
template <int D>
double initial_temperature(const Scene& scene, int body, const Vec<D>& x);

/// Particle id of each probe (nearest particle of its body at t = 0).
template <int D>
std::vector<int> locate_probes(const Scene& scene, const MechanicsState<D>& s);

/// The scene's walls in D dimensions (the first D components).
template <int D>
std::vector<Wall<D>> scene_walls(const Scene& scene);

/// The coupled scene's schedule, decided at setup and printed in the plan.
struct CouplingSchedule {
  double interval = 0.0;            ///< s
  std::string interval_reason;      ///< how the interval was chosen
  std::vector<bool> conduct;        ///< per phase
  std::vector<std::string> reason;  ///< per phase: why conduction runs or is skipped
};

/// Decide the coupling interval and, per phase, whether conduction runs (the
/// adiabatic skip of ConductionMode::Auto), with the reasons for the plan print.
template <int D>
CouplingSchedule plan_coupling(const Scene& scene, const MechanicsState<D>& s);

/// The coupling of a thermomechanical scene on `s` (its steps not yet in a plan).
template <int D>
std::unique_ptr<ThermalCoupling<D>> make_coupling(const Scene& scene, MechanicsState<D>& s,
                                                  const CouplingSchedule& schedule);

}  // namespace thermosph
