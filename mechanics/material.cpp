#include "mechanics/material.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "sph/errors.hpp"

namespace thermosph {

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void validate_thermal(const Material& m) {
  if (!(m.taylor_quinney >= 0.0 && m.taylor_quinney <= 1.0))
    throw ConfigError("taylor_quinney", num(m.taylor_quinney), "expected 0 <= beta <= 1 (dimensionless)");
  // 1e-3 1/K is about five times the largest linear expansion coefficient of common
  // engineering solids (polymers, ~2e-4 1/K); a larger value is a unit slip.
  if (!(m.expansion_coefficient >= 0.0 && m.expansion_coefficient <= 1e-3))
    throw ConfigError("expansion_coefficient", num(m.expansion_coefficient), "expected 0 <= alpha <= 1e-3 (1/K)");
  if (!(m.thermal_softening >= 0.0 && m.thermal_softening < 1.0))
    throw ConfigError("thermal_softening", num(m.thermal_softening), "expected 0 <= thermal_softening < 1 (1/K)");
  if (!(m.reference_temperature > 0.0))
    throw ConfigError("reference_temperature", num(m.reference_temperature), "expected T_ref > 0 (K)");
  if (!(m.melt_temperature >= 0.0) || (m.melt_temperature > 0.0 && !(m.melt_temperature > m.reference_temperature)))
    throw ConfigError("melt_temperature", num(m.melt_temperature),
                      "expected 0 (no melting) or T_melt > T_ref = " + num(m.reference_temperature) + " (K)");
}

void validate_johnson_cook(const JohnsonCookParameters& jc) {
  if (!(jc.a > 0.0)) throw ConfigError("johnson_cook.A", num(jc.a), "expected A > 0 (Pa)");
  if (!(jc.b >= 0.0)) throw ConfigError("johnson_cook.B", num(jc.b), "expected B >= 0 (Pa)");
  if (!(jc.n > 0.0 && jc.n <= 2.0))
    throw ConfigError("johnson_cook.n", num(jc.n), "expected 0 < n <= 2 (dimensionless)");
  if (!(jc.c >= 0.0)) throw ConfigError("johnson_cook.C", num(jc.c), "expected C >= 0 (dimensionless)");
  if (!(jc.reference_strain_rate > 0.0))
    throw ConfigError("johnson_cook.reference_strain_rate", num(jc.reference_strain_rate),
                      "expected eps_dot_0 > 0 (1/s)");
  if (!(jc.m > 0.0)) throw ConfigError("johnson_cook.m", num(jc.m), "expected m > 0 (dimensionless)");
  if (!(jc.room_temperature > 0.0))
    throw ConfigError("johnson_cook.room_temperature", num(jc.room_temperature), "expected T_room > 0 (K)");
  if (!(jc.melt_temperature > jc.room_temperature))
    throw ConfigError("johnson_cook.melt_temperature", num(jc.melt_temperature),
                      "expected T_melt > T_room = " + num(jc.room_temperature) + " (K)");
}

}  // namespace

void Material::validate() const {
  // Upper bounds a solid can have (osmium 22.6e3 kg/m^3, diamond ~1.2e12 Pa), with
  // margin: beyond them a number is a typo, and the time step would underflow.
  if (!(density > 0.0 && density <= 1e5))
    throw ConfigError("density", num(density), "expected 0 < density <= 1e5 (kg/m^3)");
  if (!(youngs_modulus > 0.0 && youngs_modulus <= 1e13))
    throw ConfigError("youngs_modulus", num(youngs_modulus), "expected 0 < E <= 1e13 (Pa)");
  if (!(poisson_ratio > -1.0 && poisson_ratio < 0.5))
    throw ConfigError("poisson_ratio", num(poisson_ratio), "expected -1 < nu < 0.5 (dimensionless)");
  // Johnson-Cook carries its own initial yield stress A; sigma_s is then unused.
  if (strength == StrengthModel::Bilinear && !(yield_stress > 0.0))
    throw ConfigError("yield_stress", num(yield_stress), "expected sigma_s > 0 (Pa)");
  if (!(tangent_modulus >= 0.0 && tangent_modulus < youngs_modulus))
    throw ConfigError("tangent_modulus", num(tangent_modulus),
                      "expected 0 <= E_T < E = " + num(youngs_modulus) + " (Pa)");
  if (eos == EosKind::MieGruneisen) {
    if (!(mg_sound_speed > 0.0)) throw ConfigError("mie_gruneisen.c0", num(mg_sound_speed), "expected c0 > 0 (m/s)");
    if (!(mg_slope >= 1.0 && mg_slope < 5.0))
      throw ConfigError("mie_gruneisen.s", num(mg_slope), "expected 1 <= s < 5 (dimensionless)");
    if (!(mg_gamma >= 0.0 && mg_gamma < 10.0))
      throw ConfigError("mie_gruneisen.gamma0", num(mg_gamma), "expected 0 <= Gamma0 < 10 (dimensionless)");
  }
  validate_thermal(*this);
  if (strength == StrengthModel::JohnsonCook) validate_johnson_cook(johnson_cook);
}

double Material::longitudinal_speed(double rho) const {
  double k = bulk_modulus();
  if (eos == EosKind::MieGruneisen) k = density * mg_sound_speed * mg_sound_speed;
  return std::sqrt((k + 4.0 / 3.0 * shear_modulus()) / rho);
}

double Material::plane_strain_bar_speed() const {
  return std::sqrt(youngs_modulus / (density * (1.0 - poisson_ratio * poisson_ratio)));
}

Mat3 jaumann_trial_stress(const Mat3& s, const Mat3& l, double g, double dt) {
  const Mat3 d = 0.5 * (l + l.transpose());
  const Mat3 w = 0.5 * (l - l.transpose());
  const Mat3 d_dev = d - d.trace() / 3.0 * Mat3::Identity();
  return s + dt * (2.0 * g * d_dev + w * s - s * w);
}

ReturnMapping j2_radial_return(const Mat3& trial, double eps_p, const Material& m) {
  const double q = von_mises(trial);
  const double h = m.hardening_modulus();
  const double sigma_y = m.yield_stress + h * eps_p;
  ReturnMapping out{trial, 0.0, 0.0, sigma_y};
  if (q <= sigma_y) return out;
  const double g = m.shear_modulus();
  const double deps = (q - sigma_y) / (3.0 * g + h);
  const double sigma_y_new = sigma_y + h * deps;
  out.deviatoric_stress = trial * (sigma_y_new / q);
  out.plastic_strain_increment = deps;
  out.plastic_work_density = sigma_y_new * deps;
  out.flow_stress = sigma_y_new;
  return out;
}

namespace {

/// Johnson-Cook thermal factor 1 - T*^m, T* = clamp((T - T_room)/(T_melt - T_room), 0, 1).
double jc_thermal_factor(const JohnsonCookParameters& jc, double temperature) {
  const double t_star =
      std::clamp((temperature - jc.room_temperature) / (jc.melt_temperature - jc.room_temperature), 0.0, 1.0);
  return 1.0 - std::pow(t_star, jc.m);
}

/// Johnson-Cook rate factor 1 + C ln(max(eps_dot/eps_dot_0, 1)); C = 0 gives 1 for
/// any rate (also an infinite one).
double jc_rate_factor(const JohnsonCookParameters& jc, double rate) {
  if (jc.c == 0.0 || !(rate > jc.reference_strain_rate)) return 1.0;
  return 1.0 + jc.c * std::log(rate / jc.reference_strain_rate);
}

/// Johnson-Cook flow stress sigma_y(eps_p, dgamma/dt, T) at eps_p = eps0 + dgamma and
/// its derivative d sigma_y / d dgamma = d sigma_y/d eps_p + (1/dt) d sigma_y/d eps_dot:
///   d/d eps_p  (A + B eps^n) = B n eps^(n-1)   (+infinity at eps = 0 for n < 1),
///   d/d eps_dot (1 + C ln(eps_dot/eps_dot_0)) = C/eps_dot above eps_dot_0, 0 below,
/// so (1/dt) C/eps_dot = C/dgamma.
struct JcValue {
  double sigma_y, slope;
};
JcValue jc_flow_and_slope(const JohnsonCookParameters& jc, double eps0, double dgamma, double dt, double thermal) {
  const double eps = eps0 + dgamma;
  const double rate = dgamma / dt;
  const double strain_part = jc.a + jc.b * std::pow(eps, jc.n);
  const double rate_part = jc_rate_factor(jc, rate);
  double strain_slope = 0.0;
  if (eps > 0.0) {
    strain_slope = jc.b * jc.n * std::pow(eps, jc.n - 1.0);
  } else if (jc.b > 0.0 && jc.n <= 1.0) {  // eps = 0: B n 0^(n-1) is +inf (n < 1) or B (n = 1)
    strain_slope = jc.n < 1.0 ? std::numeric_limits<double>::infinity() : jc.b;
  }
  const double rate_slope = (jc.c > 0.0 && rate > jc.reference_strain_rate) ? jc.c / dgamma : 0.0;
  return {strain_part * rate_part * thermal, (strain_slope * rate_part + strain_part * rate_slope) * thermal};
}

/// Fill the result of a plastic return with increment dgamma and end flow stress sy:
/// S = S* (q* - 3G dgamma)/q* (= S* sy/q* on the yield surface), W_p = sy dgamma.
ReturnMapping plastic_result(const Mat3& trial, double q, double s_scale, double dgamma, double sy, int iterations) {
  ReturnMapping out;
  out.deviatoric_stress = trial * (s_scale / q);
  out.plastic_strain_increment = dgamma;
  out.flow_stress = sy;
  out.plastic_work_density = sy * dgamma;
  out.iterations = iterations;
  return out;
}

}  // namespace

double flow_stress(const Material& m, double eps_p, double rate, double temperature) {
  if (m.strength == StrengthModel::Bilinear) {
    // sigma_y = (sigma_s + H eps_p) max(0, 1 - thermal_softening (T - T_ref)), 0 when melted.
    return (m.yield_stress + m.hardening_modulus() * eps_p) * bilinear_thermal_factor(m, temperature);
  }
  // Johnson & Cook (1983): sigma_y = (A + B eps_p^n)(1 + C ln(max(eps_dot/eps_dot_0, 1)))(1 - T*^m).
  const JohnsonCookParameters& jc = m.johnson_cook;
  return (jc.a + jc.b * std::pow(eps_p, jc.n)) * jc_rate_factor(jc, rate) * jc_thermal_factor(jc, temperature);
}

ReturnMapping radial_return(const Mat3& trial, double eps_p, double temperature, double dt, const Material& m) {
  const double q = von_mises(trial);  // q* = sqrt(3/2 S*:S*)
  const double g = m.shear_modulus();
  if (m.melted_at(temperature)) {
    // Melted: no deviatoric strength, the trial deviator relaxes to zero in this step:
    // dgamma = q*/(3G). The energy dissipated is the elastic deviatoric energy it
    // releases, S*:S*/(4G) = q*^2/(6G) (not sigma_y,new dgamma, which is 0 here).
    ReturnMapping out;
    out.deviatoric_stress = Mat3::Zero();
    out.plastic_strain_increment = q / (3.0 * g);
    out.plastic_work_density = q * q / (6.0 * g);
    out.melted = true;
    return out;
  }
  const double sigma_y0 = flow_stress(m, eps_p, 0.0, temperature);
  if (q <= sigma_y0) {
    ReturnMapping out;
    out.deviatoric_stress = trial;
    out.flow_stress = sigma_y0;
    return out;
  }

  if (m.strength == StrengthModel::Bilinear) {
    // The bilinear law is linear in dgamma at fixed T: sigma_y(eps_p + dgamma) =
    // sigma_y0 + f H dgamma with f the thermal factor, so the consistency condition
    // q* - 3G dgamma = sigma_y0 + f H dgamma has the closed form (Simo & Hughes box 3.1)
    //   dgamma = (q* - sigma_y0)/(3G + f H);  S = S* sigma_y,new/q*.
    // With f = 1 these are the operations of j2_radial_return, bit for bit.
    const double fh = m.hardening_modulus() * bilinear_thermal_factor(m, temperature);
    const double dgamma = (q - sigma_y0) / (3.0 * g + fh);
    const double sigma_y_new = sigma_y0 + fh * dgamma;
    return plastic_result(trial, q, sigma_y_new, dgamma, sigma_y_new, 0);
  }

  if (!(dt > 0.0)) throw std::invalid_argument("radial_return: Johnson-Cook needs dt > 0, got " + num(dt));
  // Johnson-Cook: solve r(dgamma) = q* - 3G dgamma - sigma_y(eps_p + dgamma, dgamma/dt, T) = 0.
  // r(0) = q* - sigma_y0 > 0 and r(q*/3G) = -sigma_y <= 0, and r is strictly decreasing
  // (sigma_y does not decrease with eps_p or the rate), so the root is unique and
  // bracketed. Newton from the perfectly plastic estimate (q* - sigma_y0)/(3G), which
  // is an upper bound of the root; a step that leaves the bracket is replaced by a
  // Newton step in ln(dgamma) (exact for a pure power law B dgamma^n, so it handles
  // the infinite slope of eps^n at eps_p = 0 and of ln(rate) at small dgamma), and
  // if that also leaves the bracket, by bisection.
  const JohnsonCookParameters& jc = m.johnson_cook;
  const double thermal = jc_thermal_factor(jc, temperature);
  const double tolerance = return_mapping_tolerance * q;
  double lo = 0.0, hi = q / (3.0 * g);
  double x = std::min((q - sigma_y0) / (3.0 * g), hi);
  constexpr int max_iterations = 100;
  for (int it = 1; it <= max_iterations; ++it) {
    const JcValue v = jc_flow_and_slope(jc, eps_p, x, dt, thermal);
    const double r = q - 3.0 * g * x - v.sigma_y;
    if (std::abs(r) <= tolerance) return plastic_result(trial, q, q - 3.0 * g * x, x, v.sigma_y, it);
    if (r > 0.0)
      lo = x;
    else
      hi = x;
    const double slope = -3.0 * g - v.slope;  // dr/d dgamma < 0
    double next = x - r / slope;
    if (!(next > lo && next < hi) && x > 0.0) next = x * std::exp(-r / (x * slope));
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) {
      // The bracket has shrunk to adjacent doubles: the root is resolved to round-off.
      const double sy = flow_stress(m, eps_p + x, x / dt, temperature);
      return plastic_result(trial, q, q - 3.0 * g * x, x, sy, it);
    }
    x = next;
  }
  std::ostringstream msg;
  msg << "radial_return: Johnson-Cook return did not converge in " << max_iterations << " iterations (q* = " << q
      << " Pa, eps_p = " << eps_p << ", T = " << temperature << " K, dt = " << dt << " s, bracket [" << lo << ", " << hi
      << "])";
  throw std::runtime_error(msg.str());
}

}  // namespace thermosph
