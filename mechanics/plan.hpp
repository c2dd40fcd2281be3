#pragma once
// Assembles the explicit solver's time loop from the options a scene asked for:
// kick-drift-kick leapfrog (velocity Verlet), second order in dt,
//   v^{n+1/2} = v^n + dt/2 a^n,  x^{n+1} = x^n + dt v^{n+1/2},
//   [L, rho, sigma, e at n+1 from v^{n+1/2}],  a^{n+1} = F(x^{n+1}, sigma^{n+1}, v^{n+1/2}),
//   v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}.
// Only the steps the options need are in the plan (no XSPH step without XSPH,
// no ghost refresh without ghost walls, ...), and only their fields are allocated.
#include <set>

#include "mechanics/passes.hpp"
#include "sph/step.hpp"

namespace thermosph {

template <int D>
using MechanicsStep = Step<MechanicsState<D>>;

/// Fields the initial conditions (scene setup) must fill before the first step.
std::set<Field> mechanics_initial_fields();

/// Allocate the fields every mechanics state needs (call before filling particles).
template <int D>
void allocate_mechanics_fields(MechanicsState<D>& s);

/// The ordered list of steps of one mechanical time step.
template <int D>
std::vector<MechanicsStep<D>> build_mechanics_plan(MechanicsState<D>& s);

/// Complete the t = 0 state: neighbours, kernels, stresses from the EOS,
/// accelerations a^0, first dt, and the initial energy.
template <int D>
void initialise_mechanics(MechanicsState<D>& s);

/// Kinetic, internal, plastic and viscous energies and the balance, J (per depth in 2D).
struct EnergyReport {
  double kinetic = 0, internal = 0, plastic = 0, viscous = 0, wall_work = 0, heat_exchanged = 0, frozen_kinetic = 0,
         total = 0, drift = 0;
  double contact = 0;           ///< energy stored in the total-Lagrangian contact between bodies, J
  double viscous_fraction = 0;  ///< viscous dissipation / initial energy (0 without initial energy)
  /// Work the artificial stress's pair forces did on the motion, taken from the internal
  /// energy by its energy counterpart (so the total balances): a numerical energy channel,
  /// neither elastic energy nor heat. > 0: it pushed energy into the motion.
  double artificial_stress_work = 0;
  double artificial_stress_fraction = 0;  ///< artificial_stress_work / initial energy
  /// Total Lagrangian: the work the hourglass control did on the motion (taken from e), J.
  double hourglass_work = 0;
  double hourglass_fraction = 0;  ///< hourglass_work / initial energy
};
template <int D>
EnergyReport energy_report(const MechanicsState<D>& s);

}  // namespace thermosph
