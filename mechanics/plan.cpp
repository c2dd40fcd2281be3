#include "mechanics/plan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mechanics/geometry.hpp"
#include "mechanics/total_lagrangian.hpp"
#include "sph/parallel.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

std::set<Field> mechanics_initial_fields() {
  // State fields the setup fills (positions, velocities, ...) or starts at zero
  // (plastic strain and works); rates are recomputed by initialise_mechanics.
  return {Field::Temperature,      Field::EffectivePlasticStrain, Field::PlasticWork,  Field::ViscousWork,
          Field::Position,         Field::ReferencePosition,      Field::Velocity,     Field::Mass,
          Field::Density,          Field::SmoothingLength,        Field::BodyId,       Field::ParticleId,
          Field::DeviatoricStress, Field::InternalEnergy,         Field::Acceleration, Field::SoundSpeed,
          Field::Pressure,         Field::ViscosityAlpha,         Field::RingMass,     Field::ArtificialStressWork,
          Field::WallPower};  // zero until a wall adds power (none does in the total-Lagrangian scheme)
}

template <int D>
void allocate_mechanics_fields(MechanicsState<D>& s) {
  for (Field f : {Field::Position,
                  Field::ReferencePosition,
                  Field::Velocity,
                  Field::Acceleration,
                  Field::Mass,
                  Field::Density,
                  Field::DensityRate,
                  Field::SmoothingLength,
                  Field::Pressure,
                  Field::DeviatoricStress,
                  Field::SoundSpeed,
                  Field::VelocityGradient,
                  Field::InternalEnergy,
                  Field::EffectivePlasticStrain,
                  Field::PlasticWork,
                  Field::PlasticWorkRate,
                  Field::ViscousHeatingRate,
                  Field::ViscousWork,
                  Field::StressOverRho2,
                  Field::WallPower,
                  Field::BodyId,
                  Field::ParticleId})
    s.particles.allocate(f);
  if (s.options.artificial_stress.epsilon > 0.0) {
    s.particles.allocate(Field::ArtificialStress);
    s.particles.allocate(Field::ArtificialStressWork);
  }
  if (s.options.formulation == Formulation::TotalLagrangian) {
    s.particles.allocate(Field::DeformationGradient);
    if (s.options.total_lagrangian.hourglass > 0.0) s.particles.allocate(Field::HourglassWork);
  }
  if (s.options.kernel_correction) s.particles.allocate(Field::KernelCorrection);
  if (s.options.xsph_epsilon > 0.0) s.particles.allocate(Field::XsphVelocity);
  if (s.options.viscosity.switched()) s.particles.allocate(Field::ViscosityAlpha);
  if (s.options.geometry == Geometry::Axisymmetric) {
    if (D != 2) throw std::logic_error("allocate_mechanics_fields: an axisymmetric state is 2D (r, z)");
    s.particles.allocate(Field::RingMass);
    s.particles.allocate(Field::HoopStrainRate);
  }
}

namespace {

// The row-local steps (sph/step.hpp: row_step), which the runner fuses into sweeps.
template <int D>
MechanicsStep<D> viscosity_switch_step() {
  using F = Field;
  return row_step<MechanicsState<D>>("viscosity switch (Morris-Monaghan 1997)",
                                     {F::VelocityGradient, F::SoundSpeed, F::SmoothingLength, F::ViscosityAlpha},
                                     {F::ViscosityAlpha}, viscosity_switch_sweep<D>);
}

template <int D>
MechanicsStep<D> half_kick_step(bool first) {
  using F = Field;
  return row_step<MechanicsState<D>>(first ? "half kick (v^n -> v^{n+1/2})" : "half kick (v^{n+1/2} -> v^{n+1})",
                                     {F::Velocity, F::Acceleration}, {F::Velocity}, half_kick_sweep<D>);
}

template <int D>
MechanicsStep<D> drift_step(bool xsph) {
  using F = Field;
  return row_step<MechanicsState<D>>("drift (x^n -> x^{n+1})", {F::Position, xsph ? F::XsphVelocity : F::Velocity},
                                     {F::Position}, drift_sweep<D>, advance_clock<D>);
}

template <int D>
MechanicsStep<D> time_step_step(std::string name, std::vector<Field> reads) {
  return row_step<MechanicsState<D>>(std::move(name), std::move(reads), {}, time_step_sweep<D>, set_time_step<D>);
}

/// The health check in two scans (passes.hpp): the material state after the stress
/// update, the motion and dt at the end of the step.
template <int D>
MechanicsStep<D> state_health_step() {
  using F = Field;
  return row_step<MechanicsState<D>>("health check: density and stress finite, rho/rho0 in bounds",
                                     {F::Density, F::Pressure, F::DeviatoricStress}, {}, state_health_sweep<D>,
                                     report_state_health<D>);
}
template <int D>
MechanicsStep<D> health_step() {
  using F = Field;
  return row_step<MechanicsState<D>>("health check: position and velocity finite, dt above its floor",
                                     {F::Position, F::Velocity}, {}, health_sweep<D>, report_health<D>);
}

/// Whether the scene has a wall of this kind.
template <int D>
bool has_wall(const MechanicsState<D>& s, WallKind kind) {
  for (const auto& w : s.walls)
    if (w.kind == kind) return true;
  return false;
}

/// Kinematic walls (both formulations): the capture between the first half kick and the
/// drift, the reaction after the last force pass.
/// `backstop_only`: the scene has no kinematic wall, only rigid ghost walls holding the
/// particles that are not their contacts (the step's name says so).
template <int D>
MechanicsStep<D> kinematic_capture_step(bool xsph, bool backstop_only = false) {
  using F = Field;
  std::vector<F> reads{F::Position, F::Velocity, F::Mass, F::BodyId}, writes{F::Velocity};
  if (xsph) {
    reads.push_back(F::XsphVelocity);
    writes.push_back(F::XsphVelocity);
  }
  return {std::string(backstop_only ? "rigid ghost walls' backstop (particles without images)" : "kinematic walls") +
              ": capture, no particle nearer than half its spacing (v_n^{n+1/2} >= (c - d)/dt)",
          reads, writes, kinematic_wall_capture<D>};
}
template <int D>
MechanicsStep<D> kinematic_reaction_step(bool backstop_only = false) {
  using F = Field;
  return row_step<MechanicsState<D>>(std::string(backstop_only ? "rigid ghost walls' backstop" : "kinematic walls") +
                                         ": reaction, a held particle's normal acceleration into the wall removed",
                                     {F::Position, F::Acceleration, F::BodyId}, {F::Acceleration},
                                     kinematic_reaction_sweep<D>, arm_kinematic_capture<D>);
}

/// The constitutive update, the same in both formulations (it sees L and rho only).
template <int D>
MechanicsStep<D> stress_step(const MechanicsState<D>& s) {
  using F = Field;
  std::vector<F> reads{F::Density, F::VelocityGradient, F::DeviatoricStress, F::EffectivePlasticStrain,
                       F::InternalEnergy};
  std::vector<F> writes{F::Pressure,    F::DeviatoricStress, F::EffectivePlasticStrain,
                        F::PlasticWork, F::PlasticWorkRate,  F::InternalEnergy,
                        F::SoundSpeed};
  const bool thermal = s.particles.has(F::Temperature);
  if (thermal) reads.push_back(F::Temperature);
  if (s.options.geometry == Geometry::Axisymmetric) reads.push_back(F::HoopStrainRate);
  if (s.particles.has(F::FlowStress)) writes.push_back(F::FlowStress);
  return row_step<MechanicsState<D>>(
      std::string("stress: EOS + Jaumann + J2 radial return") + (thermal ? " at T" : "") + ", energy (eq 15)", reads,
      writes, stress_sweep<D>, report_stress_failure<D>);
}

/// The total-Lagrangian step (mechanics/total_lagrangian.hpp): no neighbour search, no
/// kernel evaluation, no artificial stress; rigid walls by force, or by images released
/// under tension (update_mirror_contacts); symmetry planes by fixed images (refreshed in
/// the deformation pass).
template <int D>
std::vector<MechanicsStep<D>> total_lagrangian_plan(MechanicsState<D>& s) {
  using F = Field;
  std::vector<MechanicsStep<D>> plan;
  bool rigid_mirror = false;
  for (const auto& w : s.walls) rigid_mirror |= w.kind == WallKind::Ghost && !w.symmetry;
  const bool repulsive = has_wall(s, WallKind::Repulsive), kinematic = has_wall(s, WallKind::Kinematic);
  plan.push_back(half_kick_step<D>(true));
  // A rigid ghost wall holds the particles that are not its contacts as a kinematic wall
  // does (their backstop, walls.cpp: kinematic_hold).
  if (kinematic || rigid_mirror) plan.push_back(kinematic_capture_step<D>(false, !kinematic));
  plan.push_back(drift_step<D>(false));
  if (rigid_mirror)
    plan.push_back({"rigid ghost walls: a body lets go at lift-off, engages on return (unilateral mirror)",
                    {F::Position, F::Velocity, F::Mass, F::BodyId},
                    {},  // the reference pairs' kernel values, shape matrices and F offsets
                    update_mirror_contacts<D>});
  // Row-local in what it writes; it reads its reference partners' x and v (after the
  // drift), so it sweeps with the steps after it (which write neither), not with the drift.
  plan.push_back(row_step<MechanicsState<D>>("total Lagrangian: F, L = Fdot F^-1, rho = rho0 / det F (reference pairs)",
                                             {F::Position, F::Velocity},
                                             {F::DeformationGradient, F::VelocityGradient, F::Density},
                                             deformation_sweep<D>, deformation_images<D>, {F::Position, F::Velocity}));
  if (s.options.viscosity.switched()) plan.push_back(viscosity_switch_step<D>());
  plan.push_back(stress_step(s));
  plan.push_back(state_health_step<D>());
  const bool hourglass = s.options.total_lagrangian.hourglass > 0.0;
  // The momentum pass in three steps (total_lagrangian.hpp): the rows' inputs and the
  // rows' results are row-local, so the runner sweeps them with their neighbours in the plan.
  std::vector<F> input_reads{F::DeviatoricStress, F::Pressure, F::DeformationGradient, F::Density, F::SoundSpeed};
  if (s.options.viscosity.switched()) input_reads.push_back(F::ViscosityAlpha);
  if (s.options.viscosity.switched() || s.options.viscosity.balsara) input_reads.push_back(F::VelocityGradient);
  plan.push_back(row_step<MechanicsState<D>>(
      "total Lagrangian: per-row A = V0 P M^-T (first Piola-Kirchhoff) and viscosity scales", input_reads,
      {},  // the reference's A rows and the viscosity scales
      tl_row_inputs_sweep<D>, tl_row_inputs_images<D>));
  plan.push_back({std::string("total Lagrangian: momentum pairs + artificial viscosity") +
                      (hourglass ? " + hourglass control (Ganzenmueller 2015)" : ""),
                  {F::Position, F::Velocity, F::Mass, F::Density, F::SoundSpeed, F::DeformationGradient},
                  {},  // the pass's row sums
                  total_lagrangian_force_pairs<D>});
  // (No wall power: no total-Lagrangian wall has any; the repulsive walls' work is the
  // change of their stored energy, account_wall_work. The field stays at its zeros.)
  std::vector<F> force_writes{F::Acceleration, F::ViscousHeatingRate, F::ViscousWork, F::InternalEnergy};
  if (hourglass) force_writes.push_back(F::HourglassWork);
  plan.push_back(row_step<MechanicsState<D>>("total Lagrangian: a = f / m, viscous heating and work",
                                             {F::Mass, F::InternalEnergy, F::ViscousWork}, force_writes,
                                             tl_force_rows_sweep<D>));
  if (s.bodies.size() > 1)
    plan.push_back({"contact between bodies (repulsive pairs, frictionless)",
                    {F::Position, F::Mass, F::BodyId},
                    {F::Acceleration},
                    total_lagrangian_contact<D>});
  if (repulsive) {
    plan.push_back({"repulsive walls (Monaghan 1994)", {F::Position}, {F::Acceleration}, repulsive_walls<D>});
    plan.push_back({"wall work", {F::Position, F::Mass, F::WallPower}, {}, account_wall_work<D>});
  }
  if (kinematic || rigid_mirror) plan.push_back(kinematic_reaction_step<D>(!kinematic));
  plan.push_back(half_kick_step<D>(false));
  plan.push_back(time_step_step<D>("time step (CFL on h0 x smallest stretch of F + acceleration)",
                                   {F::Velocity, F::Acceleration, F::SoundSpeed}));
  plan.push_back(health_step<D>());
  std::set<Field> initial = mechanics_initial_fields();
  initial.insert(F::HourglassWork);  // accumulated from 0 (allocated with the control only)
  validate_plan(plan, initial, [&](Field f) { return s.particles.has(f); });
  return plan;
}

}  // namespace

template <int D>
std::vector<MechanicsStep<D>> build_mechanics_plan(MechanicsState<D>& s) {
  using F = Field;
  if (s.options.formulation == Formulation::TotalLagrangian) return total_lagrangian_plan(s);
  std::vector<MechanicsStep<D>> plan;
  const auto& o = s.options;
  const bool ghost_walls = has_wall(s, WallKind::Ghost), repulsive = has_wall(s, WallKind::Repulsive),
             kinematic = has_wall(s, WallKind::Kinematic);

  plan.push_back(half_kick_step<D>(true));
  if (o.xsph_epsilon > 0.0)
    plan.push_back(
        {"XSPH transport velocity", {F::Velocity, F::Mass, F::Density}, {F::XsphVelocity}, xsph_velocity<D>});
  if (kinematic) plan.push_back(kinematic_capture_step<D>(o.xsph_epsilon > 0.0));
  plan.push_back(drift_step<D>(o.xsph_epsilon > 0.0));
  [[maybe_unused]] const bool axisymmetric = o.geometry == Geometry::Axisymmetric;
  if constexpr (D == 2)
    if (axisymmetric)
      plan.push_back({"axisymmetric: planar mass m = M / (2 pi r)",
                      {F::Position, F::RingMass, F::SmoothingLength},
                      {F::Mass},
                      axisymmetric_planar_mass});
  plan.push_back({"neighbour list (Verlet skin, cell list)" + std::string(ghost_walls ? " + ghost set" : ""),
                  {F::Position, F::SmoothingLength},
                  {},
                  update_neighbours<D>,
                  true});
  // The corrected gradient needs every kernel value before the velocity gradient; the
  // plain one evaluates the kernel inside its half-list pair loop.
  if (o.kernel_correction)
    plan.push_back({"kernel values + gradient correction",
                    {F::Position, F::SmoothingLength, F::Mass, F::Density},
                    {F::KernelCorrection},
                    evaluate_kernels<D>});
  std::vector<F> grad_reads{F::Position, F::Velocity,         F::Mass,           F::Density, F::BodyId,
                            F::Pressure, F::DeviatoricStress, F::SmoothingLength};
  if (o.kernel_correction) grad_reads.push_back(F::KernelCorrection);
  plan.push_back({o.kernel_correction ? "velocity gradient + continuity rate (eq 13), half list"
                                      : "kernel values + velocity gradient + continuity rate (eq 13), half list",
                  grad_reads,
                  {F::VelocityGradient, F::DensityRate},
                  velocity_gradient<D>});
  if constexpr (D == 2)
    if (axisymmetric)
      plan.push_back({"axisymmetric: hoop strain rate <v_r / r> (kernel average) + its continuity term",
                      {F::Position, F::Velocity, F::SmoothingLength, F::Mass, F::Density, F::DensityRate},
                      {F::HoopStrainRate, F::DensityRate},
                      axisymmetric_hoop_rate});
  if (o.viscosity.switched()) plan.push_back(viscosity_switch_step<D>());
  if (o.density == DensityMode::Continuity)
    plan.push_back({"density (continuity)", {F::Density, F::DensityRate}, {F::Density}, integrate_density<D>});
  else
    plan.push_back({"density (summation)", {F::Mass}, {F::Density}, density_summation<D>});
  plan.push_back(stress_step(s));
  plan.push_back(state_health_step<D>());
  if (ghost_walls)
    plan.push_back(
        {"ghost particles: mirror state", {F::Position, F::Velocity, F::DeviatoricStress}, {}, refresh_ghosts<D>});
  std::vector<F> force_writes{F::Acceleration, F::StressOverRho2, F::ViscousHeatingRate,
                              F::ViscousWork,  F::InternalEnergy, F::WallPower};
  if (o.artificial_stress.epsilon > 0.0) {
    force_writes.push_back(F::ArtificialStress);
    force_writes.push_back(F::ArtificialStressWork);
  }
  std::vector<F> force_reads{F::Position,   F::Velocity, F::Mass,   F::Density,          F::SmoothingLength,
                             F::SoundSpeed, F::Pressure, F::BodyId, F::DeviatoricStress, F::VelocityGradient};
  if (o.viscosity.switched()) force_reads.push_back(F::ViscosityAlpha);
  plan.push_back(
      {std::string("momentum (eq 14) + artificial viscosity") + (o.viscosity.switched() ? " (switched)" : "") +
           (o.viscosity.balsara ? " (Balsara)" : "") +
           (o.artificial_stress.epsilon <= 0.0                           ? ""
            : o.artificial_stress.onset == ArtificialStressOnset::Closer ? " + artificial stress (closer pairs)"
                                                                         : " + artificial stress"),
       force_reads, force_writes, compute_forces<D>});
  if (o.artificial_heat.g1 > 0.0 || o.artificial_heat.g2 > 0.0)
    plan.push_back({"artificial heat flux",
                    {F::InternalEnergy, F::VelocityGradient, F::SoundSpeed},
                    {F::InternalEnergy},
                    artificial_heat_flux<D>});
  if (repulsive)
    plan.push_back({"repulsive walls (Monaghan 1994)", {F::Position}, {F::Acceleration}, repulsive_walls<D>});
  if constexpr (D == 2)
    if (axisymmetric)
      plan.push_back({"axisymmetric: hoop forces (sigma_rr - sigma_thth, sigma_rz) / (rho r), ring wall power",
                      {F::Position, F::SmoothingLength, F::Density, F::DeviatoricStress, F::RingMass, F::Mass,
                       F::Acceleration, F::WallPower},
                      {F::Acceleration, F::WallPower},
                      axisymmetric_hoop_forces});
  if (kinematic) plan.push_back(kinematic_reaction_step<D>());
  if (ghost_walls || repulsive)
    plan.push_back({"wall work", {F::Position, F::Mass, F::WallPower}, {}, account_wall_work<D>});
  plan.push_back(half_kick_step<D>(false));
  plan.push_back(time_step_step<D>("time step (CFL + acceleration)",
                                   {F::Velocity, F::Acceleration, F::SoundSpeed, F::SmoothingLength}));
  plan.push_back(health_step<D>());
  validate_plan(plan, mechanics_initial_fields(), [&](Field f) { return s.particles.has(f); });
  return plan;
}

template <int D>
void initialise_mechanics(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  // Kernel value at the initial spacing, in units where h = 1 (for f = W(r)/W(dp)).
  s.kernel_at_spacing_unit =
      with_kernel<D>(s.options.kernel, [&](auto k) { return decltype(k)::w(1.0 / s.options.h_factor, 1.0); });
  // Complete the repulsive walls' defaults from the materials.
  double dp_min = 1e300;
  for (const auto& b : s.bodies) dp_min = std::min(dp_min, b.spacing.minCoeff());
  for (auto& w : s.walls) {
    if (w.kind != WallKind::Repulsive) continue;
    if (w.strength <= 0.0) w.strength = default_repulsive_strength(s);
    if (w.range <= 0.0) w.range = 0.5 * dp_min;
  }
  {
    const auto& body = p.template get<Field::BodyId>();
    const auto& rho = p.template get<Field::Density>();
    const auto& e = p.template get<Field::InternalEnergy>();
    auto& pr = p.template get<Field::Pressure>();
    auto& c = p.template get<Field::SoundSpeed>();
    const std::vector<double>* temperature =
        p.has(Field::Temperature) ? &p.template get<Field::Temperature>() : nullptr;
    for (int j = 0; j < n; ++j) {
      const Material& mat = s.materials[s.bodies[body[j]].material];
      pr[j] = eos_pressure(mat, rho[j], e[j], temperature ? (*temperature)[j] : mat.reference_temperature);
      c[j] = mat.longitudinal_speed(rho[j]);
    }
  }
  if (s.options.viscosity.switched()) {  // a body at rest in smooth flow: the switch's floor
    auto& alpha = p.template get<Field::ViscosityAlpha>();
    std::fill(alpha.begin(), alpha.begin() + n, s.options.viscosity.alpha_min);
  }
  s.dt = 0.0;
  const bool repulsive = has_wall(s, WallKind::Repulsive), kinematic = has_wall(s, WallKind::Kinematic);
  if (s.options.formulation == Formulation::TotalLagrangian) {
    build_reference_configuration(s);
    total_lagrangian_deformation(s);
    total_lagrangian_forces(s);
    if (s.bodies.size() > 1) total_lagrangian_contact(s);
    if (repulsive) repulsive_walls(s);
    kinematic_wall_reactions(s);  // kinematic walls and the rigid ghost walls' backstop (none: nothing)
    compute_time_step(s);
    s.energy.repulsive_wall_energy = repulsive_wall_energy(s);
    const EnergyReport e0 = energy_report(s);
    s.energy.initial_total = e0.kinetic + e0.internal + e0.contact;
    return;
  }
  s.force_rebuild = true;
  [[maybe_unused]] const bool axisymmetric = s.options.geometry == Geometry::Axisymmetric;
  if constexpr (D == 2)
    if (axisymmetric) axisymmetric_planar_mass(s);
  update_neighbours(s);
  evaluate_kernels(s);
  velocity_gradient(s);  // sets the contact flags the force pass reads
  if constexpr (D == 2)
    if (axisymmetric) axisymmetric_hoop_rate(s);
  compute_forces(s);
  if (repulsive) repulsive_walls(s);
  if constexpr (D == 2)
    if (axisymmetric) axisymmetric_hoop_forces(s);
  if (kinematic) kinematic_wall_reactions(s);
  compute_time_step(s);
  s.energy.repulsive_wall_energy = repulsive_wall_energy(s);
  const EnergyReport e0 = energy_report(s);
  s.energy.initial_total = e0.kinetic + e0.internal;
}

template <int D>
EnergyReport energy_report(const MechanicsState<D>& s) {
  const auto& p = s.particles;
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = conserved_mass(s);  // the rings' in an axisymmetric state: J, not J/m
  const auto& e = p.template get<Field::InternalEnergy>();
  const auto& wp = p.template get<Field::PlasticWork>();
  const auto& wv = p.template get<Field::ViscousWork>();
  const double* aw =
      p.has(Field::ArtificialStressWork) ? p.template get<Field::ArtificialStressWork>().data() : nullptr;
  const double* hw = p.has(Field::HourglassWork) ? p.template get<Field::HourglassWork>().data() : nullptr;
  EnergyReport r;
  // On the team, in an order fixed by the particle count (fixed_order_sums: independent
  // of threads). Serial, the history's rows (every third step of two_bars) pulled the
  // worker's rows into the caller's cache.
  const auto sums = fixed_order_sums<6>(p.real_count(), streaming_parallel_min(), [&](int j, double* sum) {
    sum[0] += 0.5 * m[j] * v[j].squaredNorm();
    sum[1] += m[j] * e[j];
    sum[2] += m[j] * wp[j];
    sum[3] += m[j] * wv[j];
    if (aw) sum[4] += m[j] * aw[j];
    if (hw) sum[5] += m[j] * hw[j];
  });
  r.kinetic = sums[0];
  r.internal = sums[1];
  r.plastic = sums[2];
  r.viscous = sums[3];
  r.artificial_stress_work = sums[4];
  r.hourglass_work = sums[5];
  r.wall_work = s.energy.wall_work;
  r.heat_exchanged = s.energy.heat_exchanged;
  r.frozen_kinetic = s.energy.frozen_kinetic;
  r.contact = s.energy.contact_energy;
  r.total = r.kinetic + r.internal + r.contact - r.wall_work - r.heat_exchanged + r.frozen_kinetic;
  const double scale = std::abs(s.energy.initial_total) > 0.0 ? std::abs(s.energy.initial_total) : 1.0;
  r.drift = (r.total - s.energy.initial_total) / scale;
  r.viscous_fraction = s.energy.initial_total != 0.0 ? r.viscous / s.energy.initial_total : 0.0;
  r.artificial_stress_fraction =
      s.energy.initial_total != 0.0 ? r.artificial_stress_work / s.energy.initial_total : 0.0;
  r.hourglass_fraction = s.energy.initial_total != 0.0 ? r.hourglass_work / s.energy.initial_total : 0.0;
  return r;
}

#define THERMOSPH_INSTANTIATE(D)                                                      \
  template void allocate_mechanics_fields<D>(MechanicsState<D>&);                     \
  template std::vector<MechanicsStep<D>> build_mechanics_plan<D>(MechanicsState<D>&); \
  template void initialise_mechanics<D>(MechanicsState<D>&);                          \
  template EnergyReport energy_report<D>(const MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
