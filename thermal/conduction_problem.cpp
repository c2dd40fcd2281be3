#include "thermal/conduction_problem.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "sph/axis.hpp"
#include "sph/errors.hpp"

namespace thermosph {

template <int D>
void ConductionProblem<D>::setup(const std::vector<double>& temperature) {
  const int n = size();
  if (static_cast<int>(position.size()) != n || static_cast<int>(density.size()) != n ||
      static_cast<int>(smoothing_length.size()) != n || static_cast<int>(conductivity.size()) != n ||
      static_cast<int>(specific_heat.size()) != n || static_cast<int>(temperature.size()) != n)
    throw std::invalid_argument("ConductionProblem::setup: particle arrays differ in size");
  if (source.empty()) source.assign(n, 0.0);
  if (boundary.fixed.empty()) boundary.resize(n);
  if (axisymmetric && D != 2) throw std::invalid_argument("ConductionProblem::setup: axisymmetric needs D = 2");
  ConductionOperator<D> fresh(mean, eta_factor, normalise);
  fresh.continue_values_versions(operator_);
  operator_ = std::move(fresh);
  const double support = kernel_support(kernel);
  const double h_max = *std::max_element(smoothing_length.begin(), smoothing_length.end());
  const double radius = support * h_max;
  // Mirror particles: the ghost of a particle at distance d lies d behind the wall,
  // so it is within reach of some real particle whenever d < the support radius.
  // Where two non-parallel walls meet, the particle mirrored through both (a corner
  // ghost) is added too, with the composed temperature rule, and in 3D where three
  // mutually perpendicular walls meet, the particle mirrored through all three; without
  // them corner particles see a cut kernel.
  all_position_.assign(position.begin(), position.end());
  all_h_.assign(smoothing_length.begin(), smoothing_length.end());
  ghost_parent_.clear();
  ghost_sign_.clear();
  ghost_offset_.clear();
  auto rule = [&](int w, double& sign, double& offset) {  // T -> sign T + offset through wall w
    sign = walls[w].insulated ? 1.0 : -1.0;
    offset = walls[w].insulated ? 0.0 : 2.0 * walls[w].temperature;
  };
  auto mirror = [&](const Vec<D>& x, int w) { return mirror_in_plane<D>(x, walls[w].point, walls[w].normal); };
  const int nw = static_cast<int>(walls.size());
  for (int j = 0; j < n; ++j) {
    for (int w = 0; w < nw; ++w) {
      const double d = (position[j] - walls[w].point).dot(walls[w].normal);
      if (d >= radius) continue;
      double s, o;
      rule(w, s, o);
      all_position_.push_back(mirror(position[j], w));
      all_h_.push_back(smoothing_length[j]);
      ghost_parent_.push_back(j);
      ghost_sign_.push_back(s);
      ghost_offset_.push_back(o);
      for (int v = w + 1; v < nw; ++v) {
        const double dv = (position[j] - walls[v].point).dot(walls[v].normal);
        if (dv >= radius || std::abs(walls[w].normal.dot(walls[v].normal)) > 0.999) continue;
        double s2, o2;
        rule(v, s2, o2);
        all_position_.push_back(mirror(mirror(position[j], w), v));
        all_h_.push_back(smoothing_length[j]);
        ghost_parent_.push_back(j);
        ghost_sign_.push_back(s * s2);  // T_gg = s2 (s T_p + o) + o2
        ghost_offset_.push_back(s2 * o + o2);
        // In 3D the octant behind three mutually perpendicular walls (a box's corner).
        for (int u = v + 1; D == 3 && u < nw; ++u) {
          const double du = (position[j] - walls[u].point).dot(walls[u].normal);
          if (du >= radius || std::abs(walls[w].normal.dot(walls[v].normal)) > 1e-12 ||
              std::abs(walls[w].normal.dot(walls[u].normal)) > 1e-12 ||
              std::abs(walls[v].normal.dot(walls[u].normal)) > 1e-12)
            continue;
          double s3, o3;
          rule(u, s3, o3);
          all_position_.push_back(mirror(mirror(mirror(position[j], w), v), u));
          all_h_.push_back(smoothing_length[j]);
          ghost_parent_.push_back(j);
          ghost_sign_.push_back(s * s2 * s3);  // T_ggg = s3 (s2 (s T_p + o) + o2) + o3
          ghost_offset_.push_back(s3 * (s2 * o + o2) + o3);
        }
      }
    }
  }
  ring_radius_.clear();
  if (axisymmetric) {
    ring_radius_.resize(all_position_.size());
    for (std::size_t j = 0; j < ring_radius_.size(); ++j) {
      const int q = j < static_cast<std::size_t>(n) ? static_cast<int>(j) : ghost_parent_[j - n];
      if (position[q][0] < 0.0)
        throw std::invalid_argument("ConductionProblem::setup: an axisymmetric particle at r < 0");
      ring_radius_[j] = axis_radius(position[q][0], smoothing_length[q]);
    }
  }
  build_neighbour_list<D>(all_position_, n, radius * (1.0 + 1e-12), list_);
  evaluate_pair_kernel<D>(kernel, all_position_, all_h_, list_, kernel_);
  update_coefficients(temperature.data());
  assemble();
}

template <int D>
void ConductionProblem<D>::update_coefficients(const double* temperature) {
  const int n = size();
  k_now_.assign(conductivity.begin(), conductivity.end());
  c_now_.assign(specific_heat.begin(), specific_heat.end());
  if (dependence.empty()) return;
  for (int j = 0; j < n; ++j) {
    const TemperatureDependence& dep = dependence[material.empty() ? 0 : material[j]];
    if (!dep.active()) continue;
    if (!dep.valid_at(temperature[j]) && std::isfinite(temperature[j]))
      throw InstabilityError("temperature " + std::to_string(temperature[j]) + " K at particle " + std::to_string(j) +
                                 " left the range where k(T) and c(T) stay positive (slopes " +
                                 std::to_string(dep.conductivity_slope) + ", " +
                                 std::to_string(dep.specific_heat_slope) + " 1/K)",
                             0, 0.0, j);
    k_now_[j] = conductivity[j] * dep.conductivity_factor(temperature[j]);
    c_now_[j] = specific_heat[j] * dep.specific_heat_factor(temperature[j]);
  }
}

template <int D>
void ConductionProblem<D>::assemble() {
  typename ConductionOperator<D>::Inputs in;
  in.position = &all_position_;
  in.mass = &mass;
  in.density = &density;
  in.smoothing_length = &all_h_;
  in.conductivity = &k_now_;
  in.specific_heat = &c_now_;
  in.source = &source;
  in.ghost_parent = &ghost_parent_;
  in.ghost_sign = &ghost_sign_;
  in.ghost_offset = &ghost_offset_;
  in.boundary = &boundary;
  if (axisymmetric) in.ring_radius = &ring_radius_;
  operator_.assemble(list_, kernel_, in);
}

template <int D>
void ConductionProblem<D>::rhs(double, const double* temperature, double* rate) {
  bool dependent = false;
  for (const auto& d : dependence) dependent |= d.active();
  if (dependent) {
    update_coefficients(temperature);
    assemble();
  }
  operator_.apply(temperature, rate);
}

template <int D>
const SparseMatrixCsc& ConductionProblem<D>::jacobian(double, const double* temperature) {
  bool dependent = false;
  for (const auto& d : dependence) dependent |= d.active();
  if (dependent) {  // refresh, never assume constant: frozen-coefficient L(T)
    update_coefficients(temperature);
    assemble();
  }
  return operator_.matrix();
}

template <int D>
double ConductionProblem<D>::heat_content(const double* temperature) const {
  double e = 0.0;
  for (int j = 0; j < size(); ++j) e += heat_mass(j) * specific_heat[j] * temperature[j];
  return e;
}

template <int D>
double ConductionProblem<D>::heat_mass(int j) const {
  return axisymmetric ? 2.0 * std::numbers::pi * ring_radius_[j] * mass[j] : mass[j];
}

template <int D>
std::vector<unsigned char> ConductionProblem<D>::surface() const {
  std::vector<double> volume(size());
  for (int j = 0; j < size(); ++j) volume[j] = mass[j] / density[j];
  // Mirror particles count as neighbours: a wall closes the surface it stands on.
  std::vector<double> all_volume(all_position_.size());
  for (std::size_t j = 0; j < all_volume.size(); ++j)
    all_volume[j] = j < volume.size() ? volume[j] : volume[ghost_parent_[j - volume.size()]];
  return detect_surface<D>(list_, kernel_, all_volume, all_h_);
}

template <int D>
bool ConductionProblem<D>::symmetric_weights(std::vector<double>& w) const {
  // A fixed-temperature particle has a zero row (its rate is 0) but a non-zero
  // column (its neighbours feel it): no diagonal scaling makes L symmetric then.
  for (unsigned char f : boundary.fixed)
    if (f) return false;
  w.resize(size());
  for (int j = 0; j < size(); ++j) w[j] = heat_mass(j) * c_now_[j];  // the rings' when axisymmetric
  return true;
}

template class ConductionProblem<1>;
template class ConductionProblem<2>;
template class ConductionProblem<3>;

}  // namespace thermosph
