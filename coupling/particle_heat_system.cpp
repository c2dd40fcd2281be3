#include "coupling/particle_heat_system.hpp"

#include <algorithm>
#include <cmath>

#include "mechanics/geometry.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

template <int D>
ParticleHeatSystem<D>::ParticleHeatSystem(MechanicsState<D>& state, std::vector<ThermalMaterial> materials,
                                          ConductivityMean mean, double eta_factor, bool normalise,
                                          std::vector<SurfaceExchange<D>> exchange)
    : state_(state),
      materials_(std::move(materials)),
      exchange_(std::move(exchange)),
      operator_(mean, eta_factor, normalise) {
  for (const auto& m : materials_) dependent_ |= m.dependence.active();
}

template <int D>
const ThermalMaterial& ParticleHeatSystem<D>::material_of(int row) const {
  const auto& body = state_.particles.template get<Field::BodyId>();
  return materials_[state_.bodies[body[row]].material];
}

template <int D>
const SurfaceExchange<D>* ParticleHeatSystem<D>::exchange_at(const Vec<D>& x) const {
  // The last condition whose box holds x applies (later conditions override).
  const SurfaceExchange<D>* found = nullptr;
  for (const auto& c : exchange_) {
    bool inside = true;
    for (int d = 0; d < D; ++d) inside &= x[d] >= c.box_min[d] && x[d] <= c.box_max[d];
    if (inside) found = &c;
  }
  return found;
}

template <int D>
void ParticleHeatSystem<D>::refresh(const double* temperature) {
  auto& p = state_.particles;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  auto& area = p.template get<Field::ConvectionArea>();
  const auto& list = state_.neighbours;
  boundary_.resize(n);
  complete_lower_entries(list, state_.kernel);
  // A_j = V_j |sum_k V_k grad_j W_jk|; a ghost's volume is its parent's.
  parallel_blocks(n, 0, [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      Vec<D> g = Vec<D>::Zero();
      for (int e = list.begin(j); e < list.end(j); ++e) {
        const int k = list.neighbours[e];
        const int q = k < n ? k : state_.ghost_parent[k - n];
        g += (m[q] / rho[q]) * state_.kernel.grad_w[e];
      }
      // The smoothed indicator chi_h falls from 1 to 0 across a kernel width centred
      // on the surface; particles sample only its inner half (1 -> 1/2), hence the 2.
      area[j] = 2.0 * (m[j] / rho[j]) * g.norm();
    }
  });
  for (int j = 0; j < n; ++j) {
    const SurfaceExchange<D>* c = exchange_at(x[j]);
    if (!c || area[j] <= 0.0) continue;
    if (c->convection) {
      boundary_.convection_h[j] = c->h;
      boundary_.convection_t_inf[j] = c->t_inf;
    } else {
      boundary_.flux[j] = c->flux;
    }
    boundary_.surface_length[j] = area[j];
  }
  const int ghosts = p.ghost_count();
  ghost_sign_.assign(ghosts, 1.0);  // rigid walls are insulated: T_g = T_parent
  ghost_offset_.assign(ghosts, 0.0);
  ring_radius_.clear();
  if (state_.options.geometry == Geometry::Axisymmetric) {  // the axis mirror too is insulated
    const auto& h = p.template get<Field::SmoothingLength>();
    ring_radius_.resize(n + ghosts);
    for (int j = 0; j < n + ghosts; ++j) {
      const int q = j < n ? j : state_.ghost_parent[j - n];
      ring_radius_[j] = axis_radius(x[q][0], h[q]);
    }
  }
  update_coefficients(temperature);
  assemble();
}

template <int D>
void ParticleHeatSystem<D>::update_coefficients(const double* temperature) {
  const int n = size();
  k_now_.resize(n);
  c_now_.resize(n);
  for (int j = 0; j < n; ++j) {
    const ThermalMaterial& mat = material_of(j);
    k_now_[j] = mat.conductivity_at(temperature[j]);
    c_now_[j] = mat.specific_heat_at(temperature[j]);
  }
}

template <int D>
void ParticleHeatSystem<D>::assemble() {
  auto& p = state_.particles;
  typename ConductionOperator<D>::Inputs in;
  in.position = &p.template get<Field::Position>();
  in.mass = &p.template get<Field::Mass>();
  in.density = &p.template get<Field::Density>();
  in.smoothing_length = &p.template get<Field::SmoothingLength>();
  in.conductivity = &k_now_;
  in.specific_heat = &c_now_;
  in.ghost_parent = &state_.ghost_parent;
  in.ghost_sign = &ghost_sign_;
  in.ghost_offset = &ghost_offset_;
  in.boundary = &boundary_;
  if (state_.contact_active.size() == state_.neighbours.entries()) in.pair_active = &state_.contact_active;
  if (!ring_radius_.empty()) in.ring_radius = &ring_radius_;
  complete_lower_entries(state_.neighbours, state_.kernel);
  operator_.assemble(state_.neighbours, state_.kernel, in);
}

template <int D>
void ParticleHeatSystem<D>::rhs(double, const double* temperature, double* rate) {
  if (dependent_) {
    update_coefficients(temperature);
    assemble();
  }
  operator_.apply(temperature, rate);
}

template <int D>
const SparseMatrixCsc& ParticleHeatSystem<D>::jacobian(double, const double* temperature) {
  if (dependent_) {  // frozen-coefficient L(T), refreshed at every request
    update_coefficients(temperature);
    assemble();
  }
  return operator_.matrix();
}

template <int D>
double ParticleHeatSystem<D>::heat_content(const double* temperature) const {
  const auto& m = conserved_mass(state_);  // the rings' in an axisymmetric state
  double sum = 0.0;
  for (int j = 0; j < size(); ++j) sum += m[j] * material_of(j).enthalpy(temperature[j]);
  return sum;
}

template <int D>
double ParticleHeatSystem<D>::boundary_power(const double* temperature) const {
  // From the store (rows follow every reorder): the convection area of the last
  // refresh, and the condition whose box holds the particle now.
  const auto& p = state_.particles;
  const auto& x = p.template get<Field::Position>();
  const auto& area = p.template get<Field::ConvectionArea>();
  // Axisymmetric: the planar length A_j is the ring's 2 pi r A_j = (M_j / m_j) A_j.
  const auto& ring = conserved_mass(state_);
  const auto& m = p.template get<Field::Mass>();
  double sum = 0.0;
  for (int j = 0; j < size(); ++j) {
    if (area[j] <= 0.0) continue;
    const SurfaceExchange<D>* applies = exchange_at(x[j]);
    if (!applies) continue;
    sum += (ring[j] / m[j]) * area[j] *
           (applies->convection ? applies->h * (applies->t_inf - temperature[j]) : applies->flux);
  }
  return sum;
}

template <int D>
bool ParticleHeatSystem<D>::symmetric_weights(std::vector<double>& w) const {
  const auto& m = conserved_mass(state_);  // M c: the ring's heat capacity makes W J symmetric
  w.resize(size());
  for (int j = 0; j < size(); ++j) w[j] = m[j] * c_now_[j];
  return true;
}

template class ParticleHeatSystem<2>;
template class ParticleHeatSystem<3>;

}  // namespace thermosph
