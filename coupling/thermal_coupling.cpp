#include "coupling/thermal_coupling.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mechanics/geometry.hpp"
#include "mechanics/total_lagrangian.hpp"
#include "sph/errors.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

template <int D>
void ThermalCoupling<D>::allocate_fields(MechanicsState<D>& s) {
  for (Field f : {Field::Temperature, Field::HeatSourceRate, Field::FlowStress, Field::ConvectionArea})
    s.particles.allocate(f);
}

template <int D>
ThermalCoupling<D>::ThermalCoupling(MechanicsState<D>& s, std::vector<ThermalMaterial> materials,
                                    std::vector<SurfaceExchange<D>> exchange, const CouplingOptions& options)
    : state_(s), options_(options) {
  if (!(options_.interval > 0.0)) throw std::invalid_argument("ThermalCoupling: the coupling interval must be > 0");
  system_ = std::make_unique<ParticleHeatSystem<D>>(s, std::move(materials), options.mean, options.eta,
                                                    options.normalise, std::move(exchange));
}

template <int D>
ThermalCoupling<D>::~ThermalCoupling() = default;

template <int D>
double ThermalCoupling<D>::max_diffusivity(const std::vector<ThermalMaterial>& materials,
                                           const std::vector<Material>& mech) {
  double alpha = 0.0;
  for (std::size_t i = 0; i < materials.size(); ++i)
    alpha = std::max(alpha, materials[i].conductivity / (mech[i].density * materials[i].specific_heat));
  return alpha;
}

template <int D>
void ThermalCoupling<D>::add_steps(std::vector<MechanicsStep<D>>& plan) {
  using F = Field;
  // The heating reads this step's viscous heating: it goes right after the step
  // that writes it (the momentum pass), found by its declared fields, not its name.
  std::size_t after = plan.size() + 1;
  for (std::size_t i = 0; i < plan.size() && after > plan.size(); ++i)
    for (F f : plan[i].writes)
      if (f == F::ViscousHeatingRate) after = i + 1;
  if (after > plan.size()) throw std::logic_error("coupling: no step of the plan writes viscous_heating_rate");
  std::vector<F> reads{F::PlasticWorkRate, F::Temperature, F::BodyId};
  if (options_.viscous_heating) reads.push_back(F::ViscousHeatingRate);
  plan.insert(plan.begin() + static_cast<long>(after),
              MechanicsStep<D>{std::string("adiabatic heating: dH = dt (beta w_p'") +
                                   (options_.viscous_heating ? " + viscous)" : ")") + " (Taylor-Quinney)",
                               reads,
                               {F::Temperature, F::HeatSourceRate},
                               [this](MechanicsState<D>& s) { heat_adiabatically(s); }});
  std::ostringstream name;
  name << "heat conduction every " << options_.interval << " s (" << solver_name() << ")";
  plan.push_back({name.str(),
                  {F::Position, F::Mass, F::Density, F::SmoothingLength, F::Temperature, F::InternalEnergy},
                  {F::Temperature, F::InternalEnergy, F::ConvectionArea},
                  [this](MechanicsState<D>& s) { conduct_if_due(s); }});
}

template <int D>
void ThermalCoupling<D>::start() {
  const auto& t = state_.particles.template get<Field::Temperature>();
  // The total-Lagrangian mechanics keeps no current-position list: conduction builds its own.
  if (state_.options.formulation == Formulation::TotalLagrangian) current_configuration_kernels(state_);
  system_->refresh(t.data());  // surface areas and boundary data of the initial configuration
  heat0_ = system_->heat_content(t.data());
  last_conduction_ = state_.time;
  next_conduction_ = state_.time + options_.interval;
}

template <int D>
void ThermalCoupling<D>::set_clock(double t) {
  last_conduction_ = t;
  next_conduction_ = t + options_.interval;
}

template <int D>
void ThermalCoupling<D>::heat_adiabatically(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  const auto& wp_rate = p.template get<Field::PlasticWorkRate>();
  const auto& visc = p.template get<Field::ViscousHeatingRate>();
  const auto& body = p.template get<Field::BodyId>();
  auto& t = p.template get<Field::Temperature>();
  auto& source = p.template get<Field::HeatSourceRate>();
  const double dt = s.dt;
  const bool viscous = options_.viscous_heating;
  // Health in the same pass (nothing throws inside it): a temperature must be finite
  // and inside the range where the linear c(T), k(T) laws stay positive; the first
  // bad row in index order is reported after the loop.
  const int bad = parallel_reduce<int>(
      n, 0,
      [&](int begin, int end) {
        int first = n;
        for (int j = begin; j < end; ++j) {
          const int mat = s.bodies[body[j]].material;
          // Taylor-Quinney: the fraction beta of the plastic work becomes heat; the rest
          // stays as stored cold work. The viscous dissipation is all heat.
          const double rate = s.materials[mat].taylor_quinney * wp_rate[j] + (viscous ? visc[j] : 0.0);
          source[j] = rate;
          const ThermalMaterial& thermal = system_->material_of(j);
          t[j] = thermal.heated(t[j], dt * rate);
          if (!std::isfinite(t[j]) || !thermal.valid_at(t[j])) first = std::min(first, j);
        }
        return first;
      },
      [](int a, int b) { return std::min(a, b); });
  if (bad < n) {
    const auto& id = p.template get<Field::ParticleId>();
    std::ostringstream msg;
    msg << "unstable at step " << s.step << ", t = " << s.time << " s: temperature " << t[bad] << " K at particle id "
        << id[bad] << " (body '" << s.bodies[body[bad]].name
        << "') is non-finite or outside the range where c(T) and k(T) stay positive";
    throw InstabilityError(msg.str(), s.step, s.time, id[bad]);
  }
}

template <int D>
void ThermalCoupling<D>::conduct_if_due(MechanicsState<D>& s) {
  if (!options_.conduction || s.time < next_conduction_ * (1.0 - 1e-12)) return;
  conduct_to(s.time);
  while (next_conduction_ <= s.time * (1.0 + 1e-12)) next_conduction_ += options_.interval;
}

template <int D>
void ThermalCoupling<D>::conduct_to(double t_end) {
  if (!(t_end > last_conduction_)) return;
  auto& p = state_.particles;
  const int n = p.real_count();
  auto& t = p.template get<Field::Temperature>();
  auto& e = p.template get<Field::InternalEnergy>();
  // No mechanical step since the last interval (a cooling phase, or several output
  // times within one): same particles, same temperatures, so CVODE simply goes on
  // with its own step size and order instead of restarting.
  const bool continuing = integrator_ && state_.step == step_at_last_conduction_;
  if (!continuing) {
    if (state_.options.formulation == Formulation::TotalLagrangian) current_configuration_kernels(state_);
    system_->refresh(t.data());
    work_.assign(t.begin(), t.begin() + n);
  }
  if (!integrator_) {
    integrator_ = make_heat_integrator(*system_, options_.solver, last_conduction_, work_.data());
  } else if (!continuing) {
    // The temperatures changed outside the integrator (adiabatic heating): restart.
    // CVodeReInit zeroes CVODE's counters, so keep the totals.
    previous_stats_.accumulate(integrator_->stats());
    integrator_->restart(last_conduction_, work_.data());
  }
  const double before = system_->heat_content(work_.data());
  try {
    integrator_->advance_to(t_end, work_.data());
  } catch (const SolverError& e) {
    std::ostringstream msg;
    msg << "heat conduction at mechanical step " << state_.step << ", interval " << last_conduction_ << " -> " << t_end
        << " s: " << e.what();
    throw SolverError(msg.str());
  }
  for (int j = 0; j < n; ++j)
    if (!std::isfinite(work_[j])) {
      const auto& id = p.template get<Field::ParticleId>();
      std::ostringstream msg;
      msg << "unstable heat conduction at t = " << t_end << " s: non-finite temperature at particle id " << id[j];
      throw InstabilityError(msg.str(), state_.step, t_end, id[j]);
    }
  // Conduction changes the internal energy of eq 15 by the enthalpy it moves.
  for (int j = 0; j < n; ++j) {
    const ThermalMaterial& mat = system_->material_of(j);
    e[j] += mat.enthalpy(work_[j]) - mat.enthalpy(t[j]);
    t[j] = work_[j];
  }
  const double moved = system_->heat_content(work_.data()) - before;
  ledger_.surface_heat += moved;
  state_.energy.heat_exchanged += moved;
  ++ledger_.conduction_intervals;
  last_conduction_ = t_end;
  step_at_last_conduction_ = state_.step;
}

template <int D>
typename ThermalCoupling<D>::Snapshot ThermalCoupling<D>::snapshot() const {
  Snapshot s;
  s.last_conduction = last_conduction_;
  s.next_conduction = next_conduction_;
  s.heat0 = heat0_;
  s.conduction = options_.conduction;
  s.interval = options_.interval;
  s.ledger = ledger_;
  s.stats = solver_stats();
  return s;
}

template <int D>
void ThermalCoupling<D>::restore(const Snapshot& s) {
  last_conduction_ = s.last_conduction;
  next_conduction_ = s.next_conduction;
  heat0_ = s.heat0;
  step_at_last_conduction_ = -1;  // the next interval starts a new integrator
  options_.conduction = s.conduction;
  options_.interval = s.interval;
  ledger_ = s.ledger;
  previous_stats_ = s.stats;
  integrator_.reset();  // the next interval refreshes the operator and starts CVODE anew
}

template <int D>
HeatLedger ThermalCoupling<D>::ledger() const {
  HeatLedger l = ledger_;
  const auto& p = state_.particles;
  const auto& m = conserved_mass(state_);
  const auto& wp = p.template get<Field::PlasticWork>();
  const auto& wv = p.template get<Field::ViscousWork>();
  const auto& body = p.template get<Field::BodyId>();
  const auto& t = p.template get<Field::Temperature>();
  l.thermal = system_->heat_content(t.data()) - heat0_;
  for (int j = 0; j < p.real_count(); ++j) {
    const double beta = state_.materials[state_.bodies[body[j]].material].taylor_quinney;
    l.cold_work += m[j] * (1.0 - beta) * wp[j];
    l.plastic_heat += m[j] * beta * wp[j];
    if (options_.viscous_heating) l.viscous_heat += m[j] * wv[j];
  }
  return l;
}

template <int D>
HeatSolverStats ThermalCoupling<D>::solver_stats() const {
  HeatSolverStats s = previous_stats_;
  return integrator_ ? s.accumulate(integrator_->stats()) : s;
}

template <int D>
std::string ThermalCoupling<D>::solver_name() const {
  return heat_solver_name(options_.solver);
}

template <int D>
double ThermalCoupling<D>::boundary_power() const {
  // No surface exchange is applied while conduction is skipped (adiabatic).
  if (!options_.conduction) return 0.0;
  return system_->boundary_power(state_.particles.template get<Field::Temperature>().data());
}

template class ThermalCoupling<2>;
template class ThermalCoupling<3>;

}  // namespace thermosph
