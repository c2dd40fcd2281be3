#pragma once
// Thermal properties of one material, with the optional linear temperature
// dependence k(T) = k0 (1 + k_slope (T - T_ref)), c(T) = c0 (1 + c_slope (T - T_ref)).
// The specific enthalpy H(T) = int_{T_ref}^{T} c dT' is what heat sources and
// conduction change: adding q J/kg moves T to H^{-1}(H(T) + q) exactly.
#include <algorithm>
#include <cmath>

#include "thermal/conduction_problem.hpp"

namespace thermosph {

struct ThermalMaterial {
  double conductivity = 0.0;   ///< k0, W/m/K
  double specific_heat = 0.0;  ///< c0, J/kg/K
  TemperatureDependence dependence;

  /// k(T), c(T): the laws of TemperatureDependence, floored at 1e-6 of k0, c0 so
  /// that a CVODE trial state outside the valid range cannot divide by zero (the
  /// coupling's health check stops a run whose temperature leaves that range).
  double conductivity_at(double t) const { return conductivity * std::max(1e-6, dependence.conductivity_factor(t)); }
  double specific_heat_at(double t) const { return specific_heat * std::max(1e-6, dependence.specific_heat_factor(t)); }
  bool valid_at(double t) const { return dependence.valid_at(t); }
  /// H(T) = c0 [u + slope u^2 / 2], u = T - T_ref, J/kg.
  double enthalpy(double t) const {
    const double u = t - dependence.reference_temperature;
    return specific_heat * (u + 0.5 * dependence.specific_heat_slope * u * u);
  }
  /// The temperature after adding `q` J/kg at T: solves H(T') = H(T) + q, i.e.
  /// c0 s/2 u'^2 + c0 u' - (H + q) = 0 for u' = T' - T_ref (the root continuous
  /// with s -> 0), so the heat ledger sum m H(T) is exact for any c(T) slope.
  double heated(double t, double q) const {
    const double s = dependence.specific_heat_slope;
    if (s == 0.0) return t + q / specific_heat;
    const double target = (enthalpy(t) + q) / specific_heat;  // u' + s/2 u'^2 = target
    const double disc = 1.0 + 2.0 * s * target;
    if (disc <= 0.0) return std::nan("");  // beyond the maximum of H: c(T) reached 0 (health check reports it)
    return dependence.reference_temperature + 2.0 * target / (1.0 + std::sqrt(disc));
  }
};

}  // namespace thermosph
