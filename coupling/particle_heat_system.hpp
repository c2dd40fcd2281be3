#pragma once
// Heat conduction on the mechanics' own particles: the HeatSystem a CVODE
// integrator advances in a thermo-mechanical run. It keeps no copy of positions,
// neighbours or kernel values: it reads the particle store (positions, masses,
// densities, smoothing lengths, temperature), the mechanics neighbour list with
// its cached kernel gradients, and the ghost set of the rigid walls.
//
// Operator: the Brookshaw / Cleary-Monaghan form of thermal/conduction_operator.hpp
//   m_j c_j dT_j/dt = sum_k m_j m_k/(rho_j rho_k) kbar_jk (T_j - T_k) F_jk + A_j q_j,
// with the rigid walls' mirror particles insulated (T_g = T_parent: a rigid wall
// takes no heat), inter-body pairs conducting only while in contact (the
// unilateral-contact flag of the mechanics), and surface exchange on the free
// surface: q_j = h (T_inf - T_j) (convection) or a prescribed flux, through the
// area A_j = 2 V_j |sum_k V_k grad_j W_jk| (the gradient of the kernel-smoothed
// body indicator, which falls from 1 to 1/2 inside the body; summed over the body
// it approximates the perimeter, per unit depth in 2D, and it vanishes in the
// interior and on faces closed by a wall).
#include <array>
#include <vector>

#include "mechanics/state.hpp"
#include "thermal/conduction_operator.hpp"
#include "thermal/heat_integrator.hpp"
#include "thermal/thermal_material.hpp"

namespace thermosph {

/// A heat-exchange condition on the free surface inside a box.
template <int D>
struct SurfaceExchange {
  bool convection = true;  ///< true: h (T_inf - T); false: prescribed flux
  double h = 0.0;          ///< W/m^2/K
  double t_inf = 0.0;      ///< K
  double flux = 0.0;       ///< W/m^2 into the body
  Vec<D> box_min = Vec<D>::Constant(-1e30), box_max = Vec<D>::Constant(1e30);  ///< m
};

template <int D>
class ParticleHeatSystem final : public HeatSystem {
 public:
  ParticleHeatSystem(MechanicsState<D>& state, std::vector<ThermalMaterial> materials, ConductivityMean mean,
                     double eta_factor, bool normalise, std::vector<SurfaceExchange<D>> exchange);

  /// Re-read the current configuration (after particles moved or the list was
  /// rebuilt): surface areas, boundary data, coefficients at `temperature`, and
  /// the operator's values (its pattern only if the neighbour list changed).
  void refresh(const double* temperature);

  int size() const override { return state_.particles.real_count(); }
  int dimension() const override { return D; }
  void rhs(double t, const double* temperature, double* rate) override;
  const SparseMatrixCsc& jacobian(double t, const double* temperature) override;
  std::uint64_t pattern_version() const override { return operator_.pattern_version(); }
  std::uint64_t values_version() const override { return operator_.values_version(); }
  /// w_j = m_j c_j(T) of the last assembly (any mix of materials).
  bool symmetric_weights(std::vector<double>& w) const override;

  /// sum_j m_j H_j(T_j), J (per depth in 2D).
  double heat_content(const double* temperature) const;
  /// Heat entering through the surface per unit time, sum_j A_j q_j(T_j), W.
  double boundary_power(const double* temperature) const;
  const ConductionOperator<D>& op() const { return operator_; }
  const ThermalMaterial& material_of(int row) const;

 private:
  void update_coefficients(const double* temperature);
  void assemble();
  const SurfaceExchange<D>* exchange_at(const Vec<D>& x) const;
  MechanicsState<D>& state_;
  std::vector<ThermalMaterial> materials_;
  std::vector<SurfaceExchange<D>> exchange_;
  ConductionOperator<D> operator_;
  ThermalBoundary boundary_;
  std::vector<double> k_now_, c_now_, ghost_sign_, ghost_offset_;
  std::vector<double> ring_radius_;  ///< axisymmetric: r of every row (ghosts: the parent's), floored at the axis
  bool dependent_ = false;
};

}  // namespace thermosph
