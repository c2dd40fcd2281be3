#pragma once
// Elastic-plastic material models as pure functions (no particle loops):
// hypoelastic Jaumann stress rate, linear / Mie-Gruneisen equations of state, and
// J2 (von Mises) plasticity with linear isotropic hardening by radial return.
// Sign convention: tension positive, sigma = -p I + S, p > 0 in compression.
#include <string>

#include "sph/vec.hpp"

namespace thermosph {

enum class EosKind { Linear, MieGruneisen };

/// Parameters of one material, SI units. Validated by `validate()`, which throws
/// ConfigError naming the key and the accepted range.
struct Material {
  std::string name;
  double density = 0.0;          ///< reference density rho0, kg/m^3
  double youngs_modulus = 0.0;   ///< E, Pa
  double poisson_ratio = 0.0;    ///< nu, -
  double yield_stress = 0.0;     ///< initial yield stress sigma_s, Pa
  double tangent_modulus = 0.0;  ///< bilinear tangent modulus E_T (uniaxial), Pa; 0 = perfectly plastic
  EosKind eos = EosKind::Linear;
  double mg_sound_speed = 0.0;  ///< Mie-Gruneisen c0 (Hugoniot intercept), m/s
  double mg_slope = 0.0;        ///< Mie-Gruneisen s (Us-up slope), -
  double mg_gamma = 0.0;        ///< Mie-Gruneisen Gamma0, -

  /// Throws ConfigError if a value is non-physical (rho <= 0, E <= 0, nu outside
  /// (-1, 0.5), sigma_s <= 0, E_T outside [0, E), missing Mie-Gruneisen constants).
  void validate() const;

  double bulk_modulus() const { return youngs_modulus / (3.0 * (1.0 - 2.0 * poisson_ratio)); }
  double shear_modulus() const { return youngs_modulus / (2.0 * (1.0 + poisson_ratio)); }
  /// Plastic hardening modulus of the bilinear curve: H = E E_T / (E - E_T).
  double hardening_modulus() const { return youngs_modulus * tangent_modulus / (youngs_modulus - tangent_modulus); }
  /// Longitudinal (P-wave) speed sqrt((K + 4G/3)/rho) at density rho, m/s.
  double longitudinal_speed(double rho) const;
  /// Plane-strain bar speed sqrt(E / (rho0 (1 - nu^2))), m/s.
  double plane_strain_bar_speed() const;
};

/// Pressure from the equation of state, Pa (compression positive).
/// Linear:        p = K (rho/rho0 - 1).
/// Mie-Gruneisen: mu = rho/rho0 - 1;
///   mu > 0: p = rho0 c0^2 mu (1 + (1 - Gamma0/2) mu) / (1 - (s - 1) mu)^2 + Gamma0 rho0 e
///   mu <= 0: p = rho0 c0^2 mu + Gamma0 rho0 e          (Libersky et al. 1993)
double eos_pressure(const Material& m, double rho, double specific_energy);

/// Jaumann-rate trial deviatoric stress after a step dt with velocity gradient
/// L (L_ab = d v_a / d x_b, embedded in 3D; in plane strain L_zz = 0):
///   D = (L + L^T)/2,  Omega = (L - L^T)/2,
///   S_trial = S + dt (2 G (D - tr(D)/3 I) + Omega S - S Omega).
Mat3 jaumann_trial_stress(const Mat3& deviatoric_stress, const Mat3& velocity_gradient, double shear_modulus,
                          double dt);

/// Result of a J2 radial return.
struct ReturnMapping {
  Mat3 deviatoric_stress;                 ///< S on (or inside) the yield surface, Pa
  double plastic_strain_increment = 0.0;  ///< delta eps_p >= 0
  double plastic_work_density = 0.0;      ///< S : delta eps^p = sigma_y,new delta eps_p, J/m^3
};

/// J2 radial return with linear isotropic hardening (Simo & Hughes 1998, box 3.1):
///   q* = sqrt(3/2 S*:S*), sigma_y = sigma_s + H eps_p;
///   if q* > sigma_y: delta eps_p = (q* - sigma_y)/(3G + H),
///                    S = S* (sigma_y + H delta eps_p)/q*.
ReturnMapping j2_radial_return(const Mat3& trial_deviatoric_stress, double effective_plastic_strain, const Material& m);

/// von Mises equivalent stress sqrt(3/2 S:S) of a deviatoric tensor, Pa.
inline double von_mises(const Mat3& s) { return std::sqrt(1.5 * (s.array() * s.array()).sum()); }

}  // namespace thermosph
