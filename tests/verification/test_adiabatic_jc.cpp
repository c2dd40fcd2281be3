// Adiabatic shear-softening of 4340 steel: one material point in homogeneous isochoric
// compression at a constant equivalent strain rate, driven through the material
// routines exactly as the stress update drives them (Jaumann trial stress, Johnson-Cook
// radial return, Taylor-Quinney heating), against an independent RK4 solution of the
// elastic-viscoplastic ODE of the same point. The flow stress passes through a maximum
// (hardening overtaken by thermal softening) inside the strain range.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "material_fixtures.hpp"
#include "mechanics/material.hpp"

using namespace thermosph;
using thermosph::testing::steel_4340;

namespace {

constexpr double specific_heat = 477.0;  // c, J/(kg K)
constexpr double strain_rate = 1e4;      // equivalent strain rate of the drive, 1/s
constexpr double final_strain = 0.8;     // total equivalent strain at the end
constexpr double initial_temperature = 293.0;

struct Curve {
  double max_stress = 0.0;     // maximum von Mises stress, Pa
  double strain_at_max = 0.0;  // total equivalent strain there
  double final_stress = 0.0;   // von Mises stress at final_strain, Pa
  double final_temperature = 0.0;
  double final_plastic_strain = 0.0;
  int max_iterations = 0;        // largest Newton iteration count of one return
  double mean_iterations = 0.0;  // mean over the plastic steps
};

// Location and value of the maximum of the parabola through three equally spaced
// samples (x - h, y0), (x, y1), (x + h, y2).
void parabolic_peak(double x, double h, double y0, double y1, double y2, double& x_peak, double& y_peak) {
  const double curvature = y0 - 2.0 * y1 + y2;
  const double shift = curvature < 0.0 ? 0.5 * (y0 - y2) / curvature : 0.0;
  x_peak = x + shift * h;
  y_peak = y1 - 0.25 * (y0 - y2) * shift;
}

// The material point: L = rate diag(-1, 1/2, 1/2) (isochoric, equivalent strain rate
// sqrt(2/3 D:D) = rate); each step: trial stress, return at the start-of-step
// temperature, then T += beta W_p/(rho c). Pressure is constant (isochoric) and
// plays no part.
Curve material_point(const Material& m, double dt) {
  Mat3 l = Mat3::Zero();
  l(0, 0) = -strain_rate;
  l(1, 1) = l(2, 2) = 0.5 * strain_rate;
  const double g = m.shear_modulus();
  const double rho_c = m.density * specific_heat;
  const long steps = std::lround(final_strain / (strain_rate * dt));
  Mat3 s = Mat3::Zero();
  double eps_p = 0.0, temperature = initial_temperature;
  long plastic_steps = 0;
  Curve out;
  double q_prev2 = 0.0, q_prev = 0.0;
  for (long k = 1; k <= steps; ++k) {
    const ReturnMapping r = radial_return(jaumann_trial_stress(s, l, g, dt), eps_p, temperature, dt, m);
    s = r.deviatoric_stress;
    eps_p += r.plastic_strain_increment;
    temperature += m.taylor_quinney * r.plastic_work_density / rho_c;
    out.max_iterations = std::max(out.max_iterations, r.iterations);
    if (r.plastic_strain_increment > 0.0) out.mean_iterations += r.iterations, ++plastic_steps;
    const double q = von_mises(s);
    // Strain at sample k is k rate dt; a local maximum at k - 1 is refined by a parabola.
    if (k >= 3 && q_prev >= q_prev2 && q_prev > q) {
      double x, y;
      parabolic_peak((k - 1) * strain_rate * dt, strain_rate * dt, q_prev2, q_prev, q, x, y);
      if (y > out.max_stress) out.max_stress = y, out.strain_at_max = x;
    }
    q_prev2 = q_prev;
    q_prev = q;
  }
  out.final_stress = q_prev;
  out.final_temperature = temperature;
  out.final_plastic_strain = eps_p;
  if (plastic_steps > 0) out.mean_iterations /= plastic_steps;
  return out;
}

// Independent reference: the same point as an explicit ODE in (q, eps_p, T). Inverting
// the Johnson-Cook rate factor gives the plastic strain rate as a function of the state
// (the overstress form of the viscoplastic law):
//   s0 = (A + B eps_p^n)(1 - T*^m),
//   eps_dot_p = eps_dot_0 exp((q/s0 - 1)/C) if q > s0, else 0,
//   dq/dt = 3G (rate - eps_dot_p),  d eps_p/dt = eps_dot_p,  dT/dt = beta q eps_dot_p/(rho c).
// (Below eps_dot_0 = 1/s the JC rate factor is 1, so the inverse jumps from 0 to 1/s at
// q = s0; against the drive of 1e4/s that is a 1e-4 effect during the few ns when the
// point crosses first yield.) Integrated with classical RK4 at step h; the strain at
// a sample is rate t. Written from the formulas, not from flow_stress().
struct OdeState {
  double q, eps_p, t_abs;
};
Curve reference_ode(const Material& m, double h) {
  const JohnsonCookParameters& jc = m.johnson_cook;
  const double g3 = 3.0 * m.shear_modulus();
  const double rho_c = m.density * specific_heat;
  auto plastic_rate = [&](const OdeState& y) {
    const double t_star =
        std::clamp((y.t_abs - jc.room_temperature) / (jc.melt_temperature - jc.room_temperature), 0.0, 1.0);
    const double s0 = (jc.a + jc.b * std::pow(y.eps_p, jc.n)) * (1.0 - std::pow(t_star, jc.m));
    return y.q > s0 ? jc.reference_strain_rate * std::exp((y.q / s0 - 1.0) / jc.c) : 0.0;
  };
  auto rhs = [&](const OdeState& y) {
    const double ep = plastic_rate(y);
    return OdeState{g3 * (strain_rate - ep), ep, m.taylor_quinney * y.q * ep / rho_c};
  };
  auto axpy = [](const OdeState& y, double a, const OdeState& k) {
    return OdeState{y.q + a * k.q, y.eps_p + a * k.eps_p, y.t_abs + a * k.t_abs};
  };
  const long steps = std::lround(final_strain / (strain_rate * h));
  OdeState y{0.0, 0.0, initial_temperature};
  Curve out;
  double q_prev2 = 0.0, q_prev = 0.0;
  for (long k = 1; k <= steps; ++k) {
    const OdeState k1 = rhs(y);
    const OdeState k2 = rhs(axpy(y, 0.5 * h, k1));
    const OdeState k3 = rhs(axpy(y, 0.5 * h, k2));
    const OdeState k4 = rhs(axpy(y, h, k3));
    y.q += h / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q);
    y.eps_p += h / 6.0 * (k1.eps_p + 2.0 * k2.eps_p + 2.0 * k3.eps_p + k4.eps_p);
    y.t_abs += h / 6.0 * (k1.t_abs + 2.0 * k2.t_abs + 2.0 * k3.t_abs + k4.t_abs);
    if (k >= 3 && q_prev >= q_prev2 && q_prev > y.q) {
      double x, v;
      parabolic_peak((k - 1) * strain_rate * h, strain_rate * h, q_prev2, q_prev, y.q, x, v);
      if (v > out.max_stress) out.max_stress = v, out.strain_at_max = x;
    }
    q_prev2 = q_prev;
    q_prev = y.q;
  }
  out.final_stress = y.q;
  out.final_temperature = y.t_abs;
  out.final_plastic_strain = y.eps_p;
  return out;
}

}  // namespace

TEST(AdiabaticJohnsonCook, StressMaximumAndHeatingMatchTheViscoplasticOde) {
  const Material m = steel_4340();
  ASSERT_NO_THROW(m.validate());
  // Reference: RK4 at h = 1e-10 s. The stiffest rate of the ODE is 3G d(eps_dot_p)/dq =
  // 3G eps_dot_p/(C s0) ~ 1.5e8 1/s, so h lambda ~ 0.015 and the RK4 error is far
  // below the errors tested here; the run at h/2 confirms it (checked to 1e-8).
  const Curve ode = reference_ode(m, 2e-10);
  const Curve ode_fine = reference_ode(m, 1e-10);
  EXPECT_NEAR(ode.max_stress, ode_fine.max_stress, 1e-8 * ode_fine.max_stress);
  EXPECT_NEAR(ode.final_temperature, ode_fine.final_temperature, 1e-8 * ode_fine.final_temperature);

  const double dt = 1e-8;  // strain increment rate dt = 1e-4 per step
  const Curve point = material_point(m, dt);
  const Curve point_half = material_point(m, 0.5 * dt);
  const double step_strain = strain_rate * dt;
  const double rise = ode_fine.final_temperature - initial_temperature;
  for (const Curve* c : {&ode_fine, &point, &point_half})
    std::printf(
        "max %.9e Pa at strain %.8f; at strain %.2f: q %.9e Pa, T %.6f K, eps_p %.9f; iterations <= %d, mean %.2f\n",
        c->max_stress, c->strain_at_max, final_strain, c->final_stress, c->final_temperature, c->final_plastic_strain,
        c->max_iterations, c->mean_iterations);

  // The case: the maximum lies well inside the strain range and the stress then falls
  // by more than 1% (thermal softening overtakes strain hardening).
  EXPECT_GT(ode_fine.strain_at_max, 0.2);
  EXPECT_LT(ode_fine.strain_at_max, 0.6);
  EXPECT_LT(ode_fine.final_stress, 0.99 * ode_fine.max_stress);
  EXPECT_GT(point.max_iterations, 0);  // the Newton return ran (not the closed form)

  // The update is first order in dt (backward Euler for eps_p at the start-of-step
  // temperature, explicit heating). Measured at dt = 1e-8 s: max stress 1.7e-5 relative,
  // its strain 2.9e-6 (0.03 of a step), final temperature 7.1e-3 K (3.0e-5 of the 235 K
  // rise), final stress 1.7e-5 relative. The bounds are 6-7x those: 1e-4 relative,
  // 0.2 of a step, 2e-4 of the rise. A missing or wrong factor (beta, the rate term,
  // the softening) moves these by percent.
  EXPECT_NEAR(point.max_stress, ode_fine.max_stress, 1e-4 * ode_fine.max_stress);
  EXPECT_NEAR(point.strain_at_max, ode_fine.strain_at_max, 0.2 * step_strain);
  EXPECT_NEAR(point.final_temperature, ode_fine.final_temperature, 2e-4 * rise);
  EXPECT_NEAR(point.final_stress, ode_fine.final_stress, 1e-4 * ode_fine.final_stress);

  // First order: halving dt halves the error (ratio 2 within 10%).
  const double stress_ratio = (point.max_stress - ode_fine.max_stress) / (point_half.max_stress - ode_fine.max_stress);
  const double temperature_ratio = (point.final_temperature - ode_fine.final_temperature) /
                                   (point_half.final_temperature - ode_fine.final_temperature);
  std::printf("error ratios dt/(dt/2): max stress %.4f, final temperature %.4f\n", stress_ratio, temperature_ratio);
  EXPECT_NEAR(stress_ratio, 2.0, 0.2);
  EXPECT_NEAR(temperature_ratio, 2.0, 0.2);
}
