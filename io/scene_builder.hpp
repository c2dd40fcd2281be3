#pragma once
// Turns a parsed scene into the initial mechanics state: particles on each body's
// lattice (cell centres), masses rho0 dx dy, h = h_factor (dx dy)^(1/2), probes,
// initial temperatures, and for coupled scenes the coupling and its schedule.
#include <memory>
#include <string>

#include "coupling/thermal_coupling.hpp"
#include "io/scene.hpp"
#include "mechanics/state.hpp"

namespace thermosph {

/// Fill `s` from `scene` (fields allocated for the scene's options).
void build_mechanics_state(const Scene& scene, MechanicsState<2>& s);

/// Initial temperature at x in body b: the body's, or the last [[initial_temperature]]
/// circle containing x, K.
double initial_temperature(const Scene& scene, int body, const Vec<2>& x);

/// Particle id of each probe (nearest particle of its body at t = 0).
std::vector<int> locate_probes(const Scene& scene, const MechanicsState<2>& s);

/// The coupled scene's schedule, decided at setup and printed in the plan.
struct CouplingSchedule {
  double interval = 0.0;            ///< s
  std::string interval_reason;      ///< how the interval was chosen
  std::vector<bool> conduct;        ///< per phase
  std::vector<std::string> reason;  ///< per phase: why conduction runs or is skipped
};

/// Decide the coupling interval and, per phase, whether conduction runs (the
/// adiabatic skip of ConductionMode::Auto), with the reasons for the plan print.
CouplingSchedule plan_coupling(const Scene& scene, const MechanicsState<2>& s);

/// The coupling of a thermomechanical scene on `s` (its steps not yet in a plan).
std::unique_ptr<ThermalCoupling<2>> make_coupling(const Scene& scene, MechanicsState<2>& s,
                                                  const CouplingSchedule& schedule);

}  // namespace thermosph
