#pragma once
// Elastic-plastic material models as pure functions (no particle loops):
// hypoelastic Jaumann stress rate, linear / Mie-Gruneisen equations of state, and
// J2 (von Mises) plasticity with linear isotropic hardening by radial return.
// Sign convention: tension positive, sigma = -p I + S, p > 0 in compression.
#include <algorithm>
#include <string>

#include "sph/vec.hpp"

namespace thermosph {

enum class EosKind { Linear, MieGruneisen };

/// Flow-stress law of the J2 model.
enum class StrengthModel {
  Bilinear,    ///< sigma_y = (sigma_s + H eps_p) * max(0, 1 - thermal_softening (T - T_ref)), the seed's law
  JohnsonCook  ///< sigma_y = (A + B eps_p^n)(1 + C ln(eps_dot_p/eps_dot_0))(1 - T*^m)
};

/// Johnson & Cook (1983) flow stress:
///   sigma_y = (A + B eps_p^n) (1 + C ln(max(eps_dot_p / eps_dot_0, 1))) (1 - T*^m),
///   T* = clamp((T - T_room) / (T_melt - T_room), 0, 1).
/// Below eps_dot_0 the rate factor is 1 (no strengthening below the reference rate).
struct JohnsonCookParameters {
  double a = 0.0;                      ///< A, initial yield stress, Pa
  double b = 0.0;                      ///< B, hardening modulus, Pa
  double n = 1.0;                      ///< n, hardening exponent, -
  double c = 0.0;                      ///< C, strain-rate sensitivity, -
  double reference_strain_rate = 1.0;  ///< eps_dot_0, 1/s
  double m = 1.0;                      ///< m, thermal-softening exponent, -
  double room_temperature = 293.15;    ///< T_room, K
  double melt_temperature = 0.0;       ///< T_melt, K
};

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

  // Temperature coupling (used by thermo-mechanical scenes; neutral defaults).
  StrengthModel strength = StrengthModel::Bilinear;
  JohnsonCookParameters johnson_cook;     ///< used when strength == JohnsonCook
  double thermal_softening = 0.0;         ///< bilinear: 1/K, sigma_y scaled by max(0, 1 - this (T - T_ref))
  double reference_temperature = 293.15;  ///< T_ref, K: rho0, sigma_s and zero thermal strain hold at T_ref
  double melt_temperature = 0.0;          ///< K; > 0: no deviatoric strength at T >= this (bilinear; JC uses its own)
  double expansion_coefficient = 0.0;     ///< linear thermal expansion alpha, 1/K
  double taylor_quinney = 0.9;            ///< beta: fraction of plastic work turned into heat, -

  /// True if the flow stress depends on temperature (Johnson-Cook, softening, melting).
  bool temperature_dependent_strength() const {
    return strength != StrengthModel::Bilinear || thermal_softening != 0.0 || melt_temperature > 0.0;
  }
  /// Does the EOS depend on temperature (thermal expansion, eos_pressure at T)?
  bool temperature_dependent_eos() const { return expansion_coefficient != 0.0; }

  /// Melting temperature of the active strength law, K (0: none).
  double melting_point() const {
    return strength == StrengthModel::JohnsonCook ? johnson_cook.melt_temperature : melt_temperature;
  }
  /// Has the bilinear law melted at T (melt_temperature > 0 and T at or above it)? Its
  /// own test, without melting_point()'s choice of law: the many-lane stress loop calls
  /// it (with the choice in it, GCC left the loop's at-T variants one row at a time).
  bool bilinear_melted_at(double temperature) const {
    return melt_temperature > 0.0 && temperature >= melt_temperature;
  }
  /// Has the active strength law melted at T (T at or above its melting point > 0)?
  bool melted_at(double temperature) const {
    if (strength != StrengthModel::JohnsonCook) return bilinear_melted_at(temperature);  // as melting_point()
    return johnson_cook.melt_temperature > 0.0 && temperature >= johnson_cook.melt_temperature;
  }

  /// Throws ConfigError if a value is non-physical (rho <= 0, E <= 0, nu outside
  /// (-1, 0.5), sigma_s <= 0 (bilinear only), E_T outside [0, E), missing Mie-Gruneisen
  /// constants, beta outside [0, 1], alpha outside [0, 1e-3] 1/K, thermal_softening
  /// outside [0, 1) 1/K, T_ref <= 0, melt_temperature < 0 or in (0, T_ref]; Johnson-Cook:
  /// A <= 0, B < 0, n outside (0, 2], C < 0, eps_dot_0 <= 0, m <= 0, not T_melt > T_room > 0).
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
/// (Inline: the stress update's loop over particles runs it many lanes wide.)
inline double eos_pressure(const Material& m, double rho, double e) {
  const double mu = rho / m.density - 1.0;
  if (m.eos == EosKind::Linear) return m.bulk_modulus() * mu;
  const double rc2 = m.density * m.mg_sound_speed * m.mg_sound_speed;
  if (mu > 0.0) {
    const double denom = 1.0 - (m.mg_slope - 1.0) * mu;
    return rc2 * mu * (1.0 + (1.0 - 0.5 * m.mg_gamma) * mu) / (denom * denom) + m.mg_gamma * m.density * e;
  }
  return rc2 * mu + m.mg_gamma * m.density * e;
}

/// Same, with thermal expansion: the volumetric thermal strain 3 alpha (T - T_ref)
/// is subtracted from the volumetric strain, i.e. p += 3 K alpha (T - T_ref), so a
/// free block heated by dT sits at zero pressure when rho/rho0 = 1 - 3 alpha dT (to
/// first order), and a confined one carries p = 3 K alpha dT. alpha = 0: as above.
/// (Inline, as the one above.)
inline double eos_pressure(const Material& m, double rho, double e, double temperature) {
  // Compression positive. The thermal volumetric strain 3 alpha (T - T_ref) is taken
  // off the volumetric strain mu = rho/rho0 - 1 (linearised in mu), so
  //   p(rho, e, T) = p(rho, e) + 3 K alpha (T - T_ref),
  // with K the small-strain bulk stiffness of the EOS: K = E/(3(1 - 2 nu)) for the
  // linear EOS, rho0 c0^2 (dp/dmu at mu = 0) for Mie-Gruneisen. Heating a confined
  // block raises p (compression); a free block expands until rho/rho0 = 1 - 3 alpha dT.
  const double k = m.eos == EosKind::Linear ? m.bulk_modulus() : m.density * m.mg_sound_speed * m.mg_sound_speed;
  return eos_pressure(m, rho, e) + 3.0 * k * m.expansion_coefficient * (temperature - m.reference_temperature);
}

/// Bilinear thermal factor f(T) = max(0, 1 - thermal_softening (T - T_ref)), 0 at or
/// above melt_temperature (when > 0): sigma_y = (sigma_s + H eps_p) f(T).
inline double bilinear_thermal_factor(const Material& m, double temperature) {
  if (m.bilinear_melted_at(temperature)) return 0.0;
  return std::max(0.0, 1.0 - m.thermal_softening * (temperature - m.reference_temperature));
}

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
  double flow_stress = 0.0;               ///< sigma_y at the end of the step, Pa
  int iterations = 0;                     ///< Newton residual evaluations (0: elastic, melted, closed form)
  bool melted = false;                    ///< T >= melting point: S = 0
};

/// Flow stress sigma_y(eps_p, eps_dot_p, T) of the material's strength law, Pa.
double flow_stress(const Material& m, double effective_plastic_strain, double plastic_strain_rate, double temperature);

/// Relative tolerance of the Newton iteration of `radial_return`: the consistency
/// residual |q* - 3 G dgamma - sigma_y(eps_p + dgamma, dgamma/dt, T)| <= this * q*.
inline constexpr double return_mapping_tolerance = 1e-12;

/// J2 radial return for any strength law at temperature T over a step dt:
/// solves the consistency condition q* - 3 G dgamma = sigma_y(eps_p + dgamma, dgamma/dt, T)
/// for dgamma >= 0 by safeguarded Newton (bracketed by [0, q*/3G]), then
/// S = S* (q* - 3 G dgamma)/q*. Bilinear without softening reduces to the closed form.
/// T >= melting point: S = 0 (the whole trial deviator is dissipated).
ReturnMapping radial_return(const Mat3& trial_deviatoric_stress, double effective_plastic_strain, double temperature,
                            double dt, const Material& m);

/// J2 radial return with linear isotropic hardening (Simo & Hughes 1998, box 3.1):
///   q* = sqrt(3/2 S*:S*), sigma_y = sigma_s + H eps_p;
///   if q* > sigma_y: delta eps_p = (q* - sigma_y)/(3G + H),
///                    S = S* (sigma_y + H delta eps_p)/q*.
ReturnMapping j2_radial_return(const Mat3& trial_deviatoric_stress, double effective_plastic_strain, const Material& m);

/// von Mises equivalent stress sqrt(3/2 S:S) of a deviatoric tensor, Pa.
inline double von_mises(const Mat3& s) { return std::sqrt(1.5 * (s.array() * s.array()).sum()); }

}  // namespace thermosph
