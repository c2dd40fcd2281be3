#pragma once
// The thermo-mechanical coupling: plastic work and artificial-viscosity
// dissipation heat the particles every mechanical step (adiabatic part, exact in
// the enthalpy), conduction runs on its own clock (CVODE over a coupling interval
// on the current configuration: Lie splitting, first order in the interval), and
// the temperature feeds back through the strength law and thermal expansion (the
// stress step reads the Temperature field).
//
// Energy: eq 15 puts all of sigma:D/rho (plus the viscous heating) into e. The
// heat equation uses the same source, so per particle
//   delta H = beta delta W_p + delta W_visc  (adiabatic step),
// the remaining (1 - beta) W_p is stored cold work, and conduction moves heat
// between particles: each interval adds its enthalpy change to e too, so the
// mechanics' energy ledger stays K + sum m e - W_wall - Q_surface = E_0.
#include <memory>
#include <string>
#include <vector>

#include "coupling/particle_heat_system.hpp"
#include "mechanics/plan.hpp"
#include "thermal/heat_integrator.hpp"

namespace thermosph {

struct CouplingOptions {
  bool conduction = true;       ///< integrate conduction (false: adiabatic)
  double interval = 0.0;        ///< coupling interval, s (> 0)
  bool viscous_heating = true;  ///< artificial-viscosity dissipation heats the material
  HeatSolverOptions solver;
  ConductivityMean mean = ConductivityMean::Harmonic;
  double eta = 0.1;
  bool normalise = true;
};

/// Heat ledger of a coupled run, J (per depth in 2D).
struct HeatLedger {
  double thermal = 0.0;       ///< sum m (H(T) - H(T_0)): heat held by the material
  double cold_work = 0.0;     ///< sum m (1 - beta) W_p: stored, not heat
  double plastic_heat = 0.0;  ///< sum over steps of m beta dW_p
  double viscous_heat = 0.0;  ///< sum over steps of m dW_visc (0 if viscous heating is off)
  double surface_heat = 0.0;  ///< heat that entered through the surface (negative: lost)
  long conduction_intervals = 0;
};

template <int D>
class ThermalCoupling {
 public:
  /// Fields a coupled state carries on top of the mechanics (call before filling).
  static void allocate_fields(MechanicsState<D>& s);

  ThermalCoupling(MechanicsState<D>& s, std::vector<ThermalMaterial> materials,
                  std::vector<SurfaceExchange<D>> exchange, const CouplingOptions& options);
  ~ThermalCoupling();

  /// Add the coupling's steps to a mechanics plan: adiabatic heating after the
  /// momentum pass (which computes this step's viscous heating), conduction on its
  /// own clock at the end of the step.
  void add_steps(std::vector<MechanicsStep<D>>& plan);

  /// Record the initial heat content (call after the temperatures are set).
  void start();

  /// Integrate conduction (and surface exchange) from the last conduction time to
  /// `t` on the current configuration. Used by the conduction step and by cooling
  /// phases (frozen particles, CVODE's own steps).
  void conduct_to(double t);

  /// Switch conduction on or off from now on (per phase).
  void set_conduction(bool on) { options_.conduction = on; }
  bool conducting() const { return options_.conduction; }
  double interval() const { return options_.interval; }
  /// Move the conduction clock (when a phase starts with conduction switched on).
  void set_clock(double t);

  /// What a checkpoint keeps of the coupling: the conduction clock, the ledger and
  /// the solver totals. CVODE itself restarts at every interval of a mechanics phase,
  /// so its internals are not needed there (a restart inside a cooling phase
  /// restarts CVODE: within its tolerance, not bit for bit).
  struct Snapshot {
    double last_conduction = 0.0, next_conduction = 0.0, heat0 = 0.0;
    bool conduction = true;
    double interval = 0.0;
    HeatLedger ledger;
    HeatSolverStats stats;
  };
  Snapshot snapshot() const;
  /// The next interval starts CVODE anew (as after a restore), even without a
  /// mechanical step in between.
  void restart_integrator() { step_at_last_conduction_ = -1; }
  void restore(const Snapshot& s);

  HeatLedger ledger() const;
  HeatSolverStats solver_stats() const;
  std::string solver_name() const;
  double boundary_power() const;
  const ParticleHeatSystem<D>& system() const { return *system_; }
  /// Largest thermal diffusivity k/(rho c) over the materials, m^2/s.
  static double max_diffusivity(const std::vector<ThermalMaterial>& materials, const std::vector<Material>& mech);

 private:
  void heat_adiabatically(MechanicsState<D>& s);
  void conduct_if_due(MechanicsState<D>& s);
  MechanicsState<D>& state_;
  CouplingOptions options_;
  std::unique_ptr<ParticleHeatSystem<D>> system_;
  std::unique_ptr<HeatIntegrator> integrator_;
  std::vector<double> work_;  ///< temperatures handed to the integrator
  double last_conduction_ = 0.0, next_conduction_ = 0.0;
  double heat0_ = 0.0;
  long step_at_last_conduction_ = -1;  ///< mechanics step count at the last interval
  HeatLedger ledger_;
  HeatSolverStats previous_stats_;  ///< accumulated over integrator rebuilds
};

}  // namespace thermosph
