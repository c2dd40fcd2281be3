#include "mechanics/material.hpp"

#include <cmath>
#include <sstream>

#include "sph/errors.hpp"

namespace thermosph {

namespace {
std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

void Material::validate() const {
  if (!(density > 0.0)) throw ConfigError("density", num(density), "expected density > 0 (kg/m^3)");
  if (!(youngs_modulus > 0.0)) throw ConfigError("youngs_modulus", num(youngs_modulus), "expected E > 0 (Pa)");
  if (!(poisson_ratio > -1.0 && poisson_ratio < 0.5))
    throw ConfigError("poisson_ratio", num(poisson_ratio), "expected -1 < nu < 0.5 (dimensionless)");
  if (!(yield_stress > 0.0)) throw ConfigError("yield_stress", num(yield_stress), "expected sigma_s > 0 (Pa)");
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
}

double Material::longitudinal_speed(double rho) const {
  double k = bulk_modulus();
  if (eos == EosKind::MieGruneisen) k = density * mg_sound_speed * mg_sound_speed;
  return std::sqrt((k + 4.0 / 3.0 * shear_modulus()) / rho);
}

double Material::plane_strain_bar_speed() const {
  return std::sqrt(youngs_modulus / (density * (1.0 - poisson_ratio * poisson_ratio)));
}

double eos_pressure(const Material& m, double rho, double e) {
  const double mu = rho / m.density - 1.0;
  if (m.eos == EosKind::Linear) return m.bulk_modulus() * mu;
  const double rc2 = m.density * m.mg_sound_speed * m.mg_sound_speed;
  if (mu > 0.0) {
    const double denom = 1.0 - (m.mg_slope - 1.0) * mu;
    return rc2 * mu * (1.0 + (1.0 - 0.5 * m.mg_gamma) * mu) / (denom * denom) + m.mg_gamma * m.density * e;
  }
  return rc2 * mu + m.mg_gamma * m.density * e;
}

Mat3 jaumann_trial_stress(const Mat3& s, const Mat3& l, double g, double dt) {
  const Mat3 d = 0.5 * (l + l.transpose());
  const Mat3 w = 0.5 * (l - l.transpose());
  const Mat3 d_dev = d - d.trace() / 3.0 * Mat3::Identity();
  return s + dt * (2.0 * g * d_dev + w * s - s * w);
}

ReturnMapping j2_radial_return(const Mat3& trial, double eps_p, const Material& m) {
  ReturnMapping out{trial, 0.0, 0.0};
  const double q = von_mises(trial);
  const double h = m.hardening_modulus();
  const double sigma_y = m.yield_stress + h * eps_p;
  if (q <= sigma_y) return out;
  const double g = m.shear_modulus();
  const double deps = (q - sigma_y) / (3.0 * g + h);
  const double sigma_y_new = sigma_y + h * deps;
  out.deviatoric_stress = trial * (sigma_y_new / q);
  out.plastic_strain_increment = deps;
  out.plastic_work_density = sigma_y_new * deps;
  return out;
}

}  // namespace thermosph
