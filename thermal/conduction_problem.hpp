#pragma once
// A conduction problem on fixed particles: particle data, walls and boundary
// conditions, the neighbour list and kernel values, the assembled operator, and
// the HeatSystem interface a HeatIntegrator advances. Used by the thermal-only
// scenes and the tests; the coupled solver will feed it moving particles.
#include <vector>

#include "thermal/conduction_operator.hpp"
#include "thermal/heat_integrator.hpp"

namespace thermosph {

/// Optional linear temperature dependence: k(T) = k0 (1 + k_slope (T - t_ref)),
/// c(T) = c0 (1 + c_slope (T - t_ref)). With non-zero slopes the Jacobian
/// (frozen-coefficient operator L(T)) is reassembled at every Jacobian request.
struct TemperatureDependence {
  double conductivity_slope = 0.0;     ///< 1/K
  double specific_heat_slope = 0.0;    ///< 1/K
  double reference_temperature = 0.0;  ///< K
  bool active() const { return conductivity_slope != 0.0 || specific_heat_slope != 0.0; }
  /// k(T)/k0 and c(T)/c0 (unclamped).
  double conductivity_factor(double t) const { return 1.0 + conductivity_slope * (t - reference_temperature); }
  double specific_heat_factor(double t) const { return 1.0 + specific_heat_slope * (t - reference_temperature); }
  /// True where both linear laws stay clearly positive (factor > 1%): outside it
  /// they describe no material, and a run stops (never clamps silently).
  bool valid_at(double t) const { return conductivity_factor(t) > 0.01 && specific_heat_factor(t) > 0.01; }
};

template <int D>
class ConductionProblem final : public HeatSystem {
 public:
  // Real-particle data (size n), SI units. Fill, then call setup().
  Array<Vec<D>> position;
  std::vector<double> mass, density, smoothing_length;
  std::vector<double> conductivity, specific_heat;  ///< at the reference state (k0, c0)
  std::vector<double> source;                       ///< specific heat source s, W/kg
  std::vector<int> material;                        ///< index into dependence (optional)
  std::vector<TemperatureDependence> dependence;    ///< per material (optional)
  ThermalBoundary boundary;
  std::vector<ThermalWall<D>> walls;
  KernelKind kernel = KernelKind::CubicSpline;
  ConductivityMean mean = ConductivityMean::Harmonic;
  double eta_factor = 0.1;
  bool normalise = true;  ///< second-moment normalisation (see ConductionOperator)
  /// Axisymmetric (r, z), D = 2 only: x = r >= 0, y = z; `mass` is planar (rho dr dz),
  /// each particle a ring of mass 2 pi r m. The operator takes the ring weights
  /// rbar_jk / r_j (ConductionOperator::Inputs::ring_radius), the heat content and the
  /// symmetric weights the rings' 2 pi r m c. The axis needs an insulated wall (x = 0).
  bool axisymmetric = false;

  ConductionProblem() : operator_(ConductivityMean::Harmonic, 0.1) {}

  /// Build mirror particles for the walls, the neighbour list and kernel values,
  /// and assemble L at temperature `temperature` (size n). Call again after
  /// particles moved: the pattern version then changes and integrators must restart.
  void setup(const std::vector<double>& temperature);

  int size() const override { return static_cast<int>(mass.size()); }
  int dimension() const override { return D; }
  void rhs(double t, const double* temperature, double* rate) override;
  const SparseMatrixCsc& jacobian(double t, const double* temperature) override;
  std::uint64_t pattern_version() const override { return operator_.pattern_version(); }
  std::uint64_t values_version() const override { return operator_.values_version(); }
  /// w_j = m_j c_j(T) of the last assembly: m_j c_j L_jk = m_j m_k kbar F/(rho_j rho_k) is symmetric.
  bool symmetric_weights(std::vector<double>& w) const override;

  const ConductionOperator<D>& op() const { return operator_; }
  const NeighbourList& neighbours() const { return list_; }
  const PairKernel<D>& kernel_values() const { return kernel_; }
  /// Total heat content sum_j M_j c_j T_j (constant c), J (per depth in plane 2D;
  /// M_j = m_j, or the ring's 2 pi r_j m_j when axisymmetric).
  double heat_content(const double* temperature) const;
  /// The mass the heat content counts: m_j, or 2 pi r_j m_j when axisymmetric.
  double heat_mass(int j) const;
  /// Particles whose kernel support is cut by a free surface (see detect_surface).
  std::vector<unsigned char> surface() const;

 private:
  void update_coefficients(const double* temperature);
  void assemble();
  ConductionOperator<D> operator_;
  NeighbourList list_;
  PairKernel<D> kernel_;
  Array<Vec<D>> all_position_;
  std::vector<double> all_h_;
  std::vector<int> ghost_parent_;
  std::vector<double> ghost_sign_, ghost_offset_;
  std::vector<double> k_now_, c_now_;
  std::vector<double> ring_radius_;  ///< axisymmetric: r of every row (a ghost: its parent's), floored at the axis
};

}  // namespace thermosph
