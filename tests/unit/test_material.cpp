// Constitutive model: J2 radial return against the closed-form bilinear curves in
// uniaxial stress and pure shear, Jaumann objectivity, EOS, parameter validation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "material_fixtures.hpp"
#include "mechanics/material.hpp"
#include "sph/errors.hpp"

using namespace thermosph;
using thermosph::testing::steel_4340;

namespace {

Material seed_3_2() {
  Material m;
  m.name = "al";
  m.density = 2700.0;
  m.youngs_modulus = 68.9e9;
  m.poisson_ratio = 0.33;
  m.yield_stress = 0.117e9;
  m.tangent_modulus = 0.0068e9;
  return m;
}

// Drive one material point in uniaxial stress: axial strain increments d, the
// lateral strain increments found by secant iteration so that sigma_yy = sigma_zz = 0.
struct UniaxialPoint {
  Material m;
  Mat3 S = Mat3::Zero();
  double p = 0.0, eps_p = 0.0, volumetric = 0.0, work = 0.0;
  double axial_stress(double d_axial, double d_lateral, Mat3& S_out, double& p_out, double& deps_out,
                      double& w_out) const {
    Mat3 l = Mat3::Zero();
    l(0, 0) = d_axial;
    l(1, 1) = l(2, 2) = d_lateral;
    const ReturnMapping r = j2_radial_return(jaumann_trial_stress(S, l, m.shear_modulus(), 1.0), eps_p, m);
    S_out = r.deviatoric_stress;
    p_out = -m.bulk_modulus() * (volumetric + d_axial + 2 * d_lateral);  // linear EOS, small strain
    deps_out = r.plastic_strain_increment;
    w_out = r.plastic_work_density;
    return S_out(1, 1) - p_out;  // lateral stress (should vanish)
  }
  void increment(double d_axial) {
    double a = -0.33 * d_axial, b = -0.5 * d_axial;
    Mat3 s_new;
    double p_new, deps, w;
    double fa = axial_stress(d_axial, a, s_new, p_new, deps, w);
    double fb = axial_stress(d_axial, b, s_new, p_new, deps, w);
    for (int it = 0; it < 60 && std::abs(fb) > 1e-6; ++it) {
      const double c = b - fb * (b - a) / (fb - fa);
      a = b;
      fa = fb;
      b = c;
      fb = axial_stress(d_axial, b, s_new, p_new, deps, w);
    }
    S = s_new;
    p = p_new;
    eps_p += deps;
    work += w;
    volumetric += d_axial + 2 * b;
  }
};

}  // namespace

TEST(RadialReturn, UniaxialStressFollowsTheBilinearCurve) {
  UniaxialPoint pt{seed_3_2()};
  const Material& m = pt.m;
  const double E = m.youngs_modulus, ET = m.tangent_modulus, sy = m.yield_stress, H = m.hardening_modulus();
  const double de = 2e-5;
  for (int i = 1; i <= 500; ++i) {  // up to 1% axial strain, yield at 0.17%
    pt.increment(de);
    const double eps = i * de;
    const double sigma = pt.S(0, 0) - pt.p;
    const double exact = eps <= sy / E ? E * eps : sy + ET * (eps - sy / E);
    // Small-strain closed form vs incremental hypoelastic update: the only
    // difference is the increment in which yield is crossed (handled exactly by
    // the return), so 1e-6 relative holds.
    ASSERT_NEAR(sigma, exact, 1e-6 * sy) << "at axial strain " << eps;
    if (eps > sy / E) {
      EXPECT_NEAR(pt.eps_p, (sigma - sy) / H, 1e-6 * (sigma - sy) / H + 1e-12);
    }
    EXPECT_NEAR(std::sqrt(1.5 * (pt.S.array() * pt.S.array()).sum()), std::abs(sigma), 1e-6 * sy);
  }
  // Plastic work = integral of the current yield stress over eps_p.
  const double ep = pt.eps_p;
  EXPECT_NEAR(pt.work, sy * ep + 0.5 * H * ep * ep, 2e-3 * pt.work);
}

TEST(RadialReturn, PureShearFollowsTheBilinearCurve) {
  const Material m = seed_3_2();
  const double G = m.shear_modulus(), H = m.hardening_modulus();
  const double tau_y = m.yield_stress / std::sqrt(3.0);
  Mat3 S = Mat3::Zero();
  double eps_p = 0.0;
  const double dgamma = 1e-5;
  for (int i = 1; i <= 2000; ++i) {
    Mat3 d = Mat3::Zero();
    d(0, 1) = d(1, 0) = 0.5 * dgamma;  // pure shear: symmetric L, no spin
    const ReturnMapping r = j2_radial_return(jaumann_trial_stress(S, d, G, 1.0), eps_p, m);
    S = r.deviatoric_stress;
    eps_p += r.plastic_strain_increment;
    const double gamma = i * dgamma;
    // tau = G gamma elastically; afterwards d tau / d gamma = G H / (H + 3G)
    // (gamma_p = sqrt(3) eps_p, tau = (sigma_s + H eps_p)/sqrt(3)).
    const double gamma_y = tau_y / G;
    const double exact = gamma <= gamma_y ? G * gamma : tau_y + G * H / (H + 3 * G) * (gamma - gamma_y);
    ASSERT_NEAR(S(0, 1), exact, 1e-9 * tau_y) << "at gamma " << gamma;
    EXPECT_NEAR(S(0, 0), 0.0, 1e-6);
  }
  EXPECT_NEAR(std::sqrt(3.0) * S(0, 1), m.yield_stress + H * eps_p, 1e-9 * m.yield_stress);
}

TEST(RadialReturn, PerfectPlasticityStaysOnTheYieldSurface) {
  Material m = seed_3_2();
  m.tangent_modulus = 0.0;
  Mat3 S = Mat3::Zero();
  double eps_p = 0.0;
  for (int i = 0; i < 300; ++i) {
    Mat3 l = Mat3::Zero();
    l(0, 0) = 1e-4;
    l(1, 1) = -0.7e-4;
    l(0, 1) = 0.3e-4;
    const ReturnMapping r = j2_radial_return(jaumann_trial_stress(S, l, m.shear_modulus(), 1.0), eps_p, m);
    S = r.deviatoric_stress;
    eps_p += r.plastic_strain_increment;
    EXPECT_LE(von_mises(S), m.yield_stress * (1 + 1e-12));
  }
  EXPECT_NEAR(von_mises(S), m.yield_stress, 1e-9 * m.yield_stress);
  EXPECT_GT(eps_p, 0.0);
}

TEST(Jaumann, PureSpinRotatesWithoutChangingInvariants) {
  // L = spin only: S evolves as S' = W S - S W, a rotation: J2 and the trace of S^3
  // are conserved to O(dt^2) per step.
  Mat3 S;
  S << 1.0, 0.3, 0.0, 0.3, -0.4, 0.0, 0.0, 0.0, -0.6;
  Mat3 l = Mat3::Zero();
  const double omega = 1.0, dt = 1e-5;
  l(0, 1) = -omega;
  l(1, 0) = omega;
  const double j2 = (S.array() * S.array()).sum();
  for (int i = 0; i < 1000; ++i) S = jaumann_trial_stress(S, l, 1.0, dt);
  EXPECT_NEAR((S.array() * S.array()).sum(), j2, 1e-6 * j2);
  // After total angle 0.01 rad the shear component follows the rotation.
  const double theta = omega * dt * 1000;
  const double expected_sxx = 0.3 + 0.7 * std::cos(2 * theta) - 0.3 * std::sin(2 * theta);
  EXPECT_NEAR(S(0, 0), expected_sxx, 1e-6);
}

TEST(Eos, LinearAndMieGruneisen) {
  Material m = seed_3_2();
  EXPECT_NEAR(eos_pressure(m, 2700.0 * 1.01, 0.0), m.bulk_modulus() * 0.01, 1e-6);
  m.eos = EosKind::MieGruneisen;
  m.mg_sound_speed = 5328.0;
  m.mg_slope = 1.338;
  m.mg_gamma = 2.0;
  const double rc2 = 2700.0 * 5328.0 * 5328.0;
  // Tension branch is linear in mu; compression stiffens; Gamma rho0 e adds.
  EXPECT_NEAR(eos_pressure(m, 2700.0 * 0.99, 0.0), rc2 * -0.01, 1e-3);
  const double mu = 0.05;
  const double expected = rc2 * mu * (1 + (1 - 1.0) * mu) / std::pow(1 - 0.338 * mu, 2) + 2.0 * 2700.0 * 1e4;
  EXPECT_NEAR(eos_pressure(m, 2700.0 * 1.05, 1e4), expected, 1e-6 * expected);
}

TEST(MaterialValidation, RefusesNonPhysicalParameters) {
  auto expect_key = [](Material m, const std::string& key) {
    try {
      m.validate();
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key);
    }
  };
  Material m = seed_3_2();
  EXPECT_NO_THROW(m.validate());
  Material a = m;
  a.density = 0.0;
  expect_key(a, "density");
  Material b = m;
  b.poisson_ratio = 0.5;
  expect_key(b, "poisson_ratio");
  Material c = m;
  c.tangent_modulus = m.youngs_modulus;
  expect_key(c, "tangent_modulus");
  Material d = m;
  d.yield_stress = -1;
  expect_key(d, "yield_stress");
  Material e = m;
  e.eos = EosKind::MieGruneisen;
  expect_key(e, "mie_gruneisen.c0");
  EXPECT_NEAR(m.hardening_modulus(), 68.9e9 * 0.0068e9 / (68.9e9 - 0.0068e9), 1.0);
}

#include <random>

#include "mechanics/artificial_stress.hpp"

namespace {

// A deviatoric tensor of von Mises stress q in a random direction.
Mat3 random_deviator(std::mt19937& gen, double q) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat3 a;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j <= i; ++j) a(i, j) = a(j, i) = u(gen);
  a -= a.trace() / 3.0 * Mat3::Identity();
  return a * (q / von_mises(a));
}

}  // namespace

TEST(JohnsonCook, FlowStressMatchesHandValuesFor4340) {
  const Material m = steel_4340();
  // sigma_y = (A + B eps^n)(1 + C ln(max(eps_dot, 1)))(1 - T*^m), T* = (T - 293)/1500,
  // in MPa (eps_dot_0 = 1/s). Hand values, 30-digit arithmetic, rounded to 16 digits:
  struct Point {
    double eps, rate, temperature, expected_mpa;
  };
  const Point points[] = {
      // eps = 0: 0^0.26 = 0; rate 0.5 < eps_dot_0: factor 1; T* = 0: sigma = A.
      {0.0, 0.5, 293.0, 792.0},
      // 0.1^0.26 = exp(-0.26 ln 10) = exp(-0.5986721241) = 0.5495408738576246;
      // 792 + 510 * 0.5495408738576246 = 1072.265845667389.
      {0.1, 1.0, 293.0, 1072.265845667389},
      // 0.2^0.26 = exp(0.26 ln 0.2) = 0.6580634937621823 -> 792 + 510 * that = 1127.612381818713;
      // 1 + 0.014 ln 1000 = 1 + 0.014 * 6.907755278982137 = 1.096708573905750;
      // 1127.612381818713 * 1.096708573905750 = 1236.662167182867.
      {0.2, 1e3, 293.0, 1236.662167182867},
      // 0.5^0.26 = 0.8350879194283694 -> 1217.894838908468; 1 + 0.014 ln 1e4 =
      // 1 + 0.014 * 9.210340371976183 = 1.128944765207667; T* = 750/1500 = 0.5,
      // 0.5^1.03 = 0.4897101487934634, 1 - that = 0.5102898512065366;
      // 1217.894838908468 * 1.128944765207667 * 0.5102898512065366 = 701.6158883685346.
      {0.5, 1e4, 1043.0, 701.6158883685346},
      // 1^0.26 = 1 -> 1302; 1 + 0.014 ln 1e6 = 1 + 0.014 * 13.81551055796427 = 1.193417147811500;
      // T* = 1207/1500 = 0.8046666666666667, T*^1.03 = 0.7994374541522384;
      // 1302 * 1.193417147811500 * 0.2005625458477616 = 311.6399254133304.
      {1.0, 1e6, 1500.0, 311.6399254133304},
      // T = 200 K < T_room: T* clamped to 0. 0.05^0.26 = 0.4589149449906117 ->
      // 1026.046621945212; 1 + 0.014 ln 10 = 1.032236191301917; product 1059.122457134923.
      {0.05, 10.0, 200.0, 1059.122457134923},
  };
  for (const Point& p : points) {
    // 1e-12 relative: the hand values carry 16 digits and the evaluation a few
    // ulp (pow, log, three products) of round-off, ~1e-15.
    EXPECT_NEAR(flow_stress(m, p.eps, p.rate, p.temperature), p.expected_mpa * 1e6, 1e-12 * p.expected_mpa * 1e6)
        << "eps " << p.eps << " rate " << p.rate << " T " << p.temperature;
  }
  // At and above T_melt: T* = 1, no strength.
  EXPECT_EQ(flow_stress(m, 0.3, 1e3, 1793.0), 0.0);
  EXPECT_EQ(flow_stress(m, 0.3, 1e3, 2000.0), 0.0);
}

TEST(JohnsonCook, RadialReturnLandsOnTheRateDependentYieldSurface) {
  const Material m = steel_4340();
  const double g = m.shear_modulus();
  std::mt19937 gen(7);
  int cases = 0, max_iterations = 0;
  double worst = 0.0, iteration_sum = 0.0;
  for (double eps_p : {0.0, 0.02, 0.5})
    for (double temperature : {293.0, 800.0, 1500.0, 1790.0})  // 1790 K: 3 K below melt
      for (double dt : {1e-9, 1e-7, 1e-5, 1e-3})
        for (double overstress : {1.0 + 1e-9, 1.001, 1.2, 2.0, 10.0}) {
          const double sy0 = flow_stress(m, eps_p, 0.0, temperature);
          const Mat3 trial = random_deviator(gen, overstress * sy0);
          const double q = von_mises(trial);
          const ReturnMapping r = radial_return(trial, eps_p, temperature, dt, m);
          const double dg = r.plastic_strain_increment;
          const double sy = flow_stress(m, eps_p + dg, dg / dt, temperature);
          // Converged to |q* - 3G dg - sigma_y| <= 1e-12 q* <= 1e-11 sigma_y (q* <= 10 sigma_y0
          // <= 10 sigma_y), plus a few ulp of round-off: 1e-10 relative has a 10x margin.
          const double err = std::abs(von_mises(r.deviatoric_stress) - sy) / sy;
          worst = std::max(worst, err);
          ASSERT_LE(err, 1e-10) << "eps_p " << eps_p << " T " << temperature << " dt " << dt << " q*/sy0 "
                                << overstress;
          EXPECT_GT(dg, 0.0);
          EXPECT_LT(dg, q / (3.0 * g));
          EXPECT_FALSE(r.melted);
          EXPECT_GE(r.iterations, 1);
          // Radial: S is the trial deviator scaled by (q* - 3G dg)/q*.
          EXPECT_LE((r.deviatoric_stress - trial * ((q - 3.0 * g * dg) / q)).norm(), 1e-14 * q);
          EXPECT_NEAR(r.flow_stress, sy, 1e-14 * sy);
          EXPECT_NEAR(r.plastic_work_density, sy * dg, 1e-14 * sy * dg);
          max_iterations = std::max(max_iterations, r.iterations);
          iteration_sum += r.iterations;
          ++cases;
        }
  // Measured: at most 19 iterations (eps_p = 0, q* = (1 + 1e-9) sigma_y0), mean ~5.
  EXPECT_LE(max_iterations, 30);
  std::printf("JC return: %d cases, worst |q - sigma_y|/sigma_y %.2e, iterations max %d mean %.2f\n", cases, worst,
              max_iterations, iteration_sum / cases);
}

TEST(JohnsonCook, ReturnAtFirstYieldWithATinyOverstress) {
  // eps_p = 0 and n < 1: d sigma_y / d eps_p is infinite at the start. An overstress of
  // 1 Pa over A = 792 MPa puts the root at dg ~ (1 Pa / B)^(1/n) ~ 3e-34, 31 decades
  // below the bracket's top q*/3G ~ 3e-3: Newton steps from above overshoot below 0,
  // and bisection gains a decade per 3.3 halvings. The log-space Newton step takes
  // 18, 14, 10 iterations for the three cases (77, 49, 21 without it); 25 is the bound.
  const Material m = steel_4340();
  std::mt19937 gen(3);
  for (double excess : {1.0, 1e3, 1e6}) {
    const Mat3 trial = random_deviator(gen, m.johnson_cook.a + excess);
    const ReturnMapping r = radial_return(trial, 0.0, 293.0, 1e-8, m);
    const double dg = r.plastic_strain_increment;
    const double sy = flow_stress(m, dg, dg / 1e-8, 293.0);
    // Same bound as above: the residual is <= 1e-12 q*, q* ~ sigma_y.
    EXPECT_NEAR(von_mises(r.deviatoric_stress), sy, 1e-10 * sy) << "excess " << excess << " Pa";
    EXPECT_GT(dg, 0.0);
    EXPECT_LE(r.iterations, 25);
    std::printf("first yield, excess %.0e Pa: dg %.3e, %d iterations\n", excess, dg, r.iterations);
  }
}

TEST(JohnsonCook, ElasticAndMeltedReturns) {
  const Material m = steel_4340();
  const double g = m.shear_modulus();
  std::mt19937 gen(11);
  // Inside the surface: the trial is returned untouched.
  const Mat3 inside = random_deviator(gen, 0.99 * flow_stress(m, 0.1, 0.0, 600.0));
  const ReturnMapping e = radial_return(inside, 0.1, 600.0, 1e-8, m);
  EXPECT_EQ(e.deviatoric_stress, inside);
  EXPECT_EQ(e.plastic_strain_increment, 0.0);
  EXPECT_EQ(e.plastic_work_density, 0.0);
  EXPECT_EQ(e.iterations, 0);
  EXPECT_FALSE(e.melted);
  EXPECT_EQ(e.flow_stress, flow_stress(m, 0.1, 0.0, 600.0));
  // At or above T_melt: S = 0, the whole trial deviator relaxes (dg = q*/3G) and its
  // elastic energy q*^2/(6G) is dissipated.
  for (double temperature : {1793.0, 2500.0}) {
    const Mat3 trial = random_deviator(gen, 300e6);
    const ReturnMapping r = radial_return(trial, 0.2, temperature, 1e-8, m);
    EXPECT_TRUE(r.melted);
    EXPECT_EQ(r.deviatoric_stress, Mat3::Zero());
    EXPECT_EQ(r.flow_stress, 0.0);
    // 1e-14: a square root and two products of round-off.
    EXPECT_NEAR(r.plastic_strain_increment, 300e6 / (3.0 * g), 1e-14 * 300e6 / (3.0 * g));
    EXPECT_NEAR(r.plastic_work_density, 300e6 * 300e6 / (6.0 * g), 1e-14 * 300e6 * 300e6 / (6.0 * g));
    // The energy identity: S*:S*/(4G) = q*^2/(6G).
    EXPECT_NEAR(r.plastic_work_density, (trial.array() * trial.array()).sum() / (4.0 * g),
                1e-14 * r.plastic_work_density);
  }
  // 1 K below T_melt it is not melted; a tiny strength remains and is honoured.
  const ReturnMapping near = radial_return(random_deviator(gen, 300e6), 0.2, 1792.0, 1e-8, m);
  EXPECT_FALSE(near.melted);
  EXPECT_GT(near.flow_stress, 0.0);
  EXPECT_NEAR(von_mises(near.deviatoric_stress), near.flow_stress, 1e-10 * near.flow_stress);
}

TEST(RadialReturn, BilinearWithoutSofteningIsTheClosedForm) {
  const Material m = seed_3_2();
  std::mt19937 gen(5);
  for (double eps_p : {0.0, 0.01, 0.3})
    for (double overstress : {0.5, 1.0001, 1.5, 4.0, 20.0})
      for (double temperature : {m.reference_temperature, 900.0}) {  // no softening: T plays no part
        const Mat3 trial = random_deviator(gen, overstress * (m.yield_stress + m.hardening_modulus() * eps_p));
        const ReturnMapping a = radial_return(trial, eps_p, temperature, 1e-7, m);
        const ReturnMapping b = j2_radial_return(trial, eps_p, m);
        // 1e-14 relative: the same closed form, evaluated by the same operations.
        EXPECT_LE((a.deviatoric_stress - b.deviatoric_stress).norm(), 1e-14 * trial.norm());
        EXPECT_NEAR(a.plastic_strain_increment, b.plastic_strain_increment, 1e-14 * b.plastic_strain_increment);
        EXPECT_NEAR(a.plastic_work_density, b.plastic_work_density, 1e-14 * b.plastic_work_density);
        EXPECT_EQ(a.iterations, 0);
        if (overstress > 1.0) {
          EXPECT_GT(a.plastic_strain_increment, 0.0);
        } else {
          EXPECT_EQ(a.plastic_strain_increment, 0.0);
        }
      }
}

TEST(RadialReturn, BilinearWithThermalSofteningStaysOnTheSoftenedSurface) {
  Material m = seed_3_2();
  m.thermal_softening = 1.2e-3;  // 1/K: strength halves ~417 K above T_ref
  m.melt_temperature = 900.0;
  ASSERT_NO_THROW(m.validate());
  const double g = m.shear_modulus(), h = m.hardening_modulus();
  std::mt19937 gen(9);
  for (double temperature : {293.15, 400.0, 650.0, 899.0})
    for (double eps_p : {0.0, 0.05})
      for (double overstress : {1.01, 3.0}) {
        const double factor = 1.0 - m.thermal_softening * (temperature - m.reference_temperature);
        const double sy0 = (m.yield_stress + h * eps_p) * factor;
        EXPECT_NEAR(flow_stress(m, eps_p, 0.0, temperature), sy0, 1e-14 * sy0);
        const Mat3 trial = random_deviator(gen, overstress * sy0);
        const ReturnMapping r = radial_return(trial, eps_p, temperature, 1e-6, m);
        const double dg = r.plastic_strain_increment;
        const double sy = flow_stress(m, eps_p + dg, 0.0, temperature);
        // Closed form dg = (q* - sy0)/(3G + f H): exact up to round-off (1e-10 is the
        // bound the Johnson-Cook returns are held to; the closed form meets it by 1e5).
        EXPECT_NEAR(von_mises(r.deviatoric_stress), sy, 1e-10 * sy) << "T " << temperature;
        EXPECT_NEAR(dg, (overstress * sy0 - sy0) / (3.0 * g + factor * h), 1e-12 * dg);
      }
  // Bilinear melting: S = 0 at and above melt_temperature.
  const ReturnMapping melted = radial_return(random_deviator(gen, 50e6), 0.0, 900.0, 1e-6, m);
  EXPECT_TRUE(melted.melted);
  EXPECT_EQ(melted.deviatoric_stress, Mat3::Zero());
  EXPECT_EQ(flow_stress(m, 0.0, 0.0, 900.0), 0.0);
}

TEST(Eos, ThermalExpansion) {
  Material m = seed_3_2();
  m.expansion_coefficient = 23e-6;  // aluminium, 1/K
  const double k = m.bulk_modulus(), alpha = m.expansion_coefficient, t_ref = m.reference_temperature;
  const double rho0 = m.density;
  for (double dT : {10.0, 100.0, 300.0}) {
    // Confined (rho = rho0): p = 3 K alpha dT exactly (round-off of one product).
    EXPECT_NEAR(eos_pressure(m, rho0, 0.0, t_ref + dT), 3.0 * k * alpha * dT, 1e-12 * 3.0 * k * alpha * dT);
    // Free expansion, rho = rho0 / (1 + alpha dT)^3: p = K((1 + x)^-3 - 1 + 3x), x = alpha dT,
    // = K(6x^2 - 10x^3 + 15x^4 - ...): no first-order term; the series alternates with
    // decreasing terms, so |p - 6 K x^2| <= 10 K x^3, 11 with margin for round-off
    // (K * 1e-16 ~ 1e-5 Pa against 10 K x^3 >= 8 Pa here).
    const double x = alpha * dT;
    const double p_free = eos_pressure(m, rho0 / std::pow(1.0 + x, 3), 0.0, t_ref + dT);
    EXPECT_NEAR(p_free, 6.0 * k * x * x, 11.0 * k * x * x * x) << "dT " << dT;
  }
  // alpha = 0: the temperature is ignored.
  m.expansion_coefficient = 0.0;
  EXPECT_EQ(eos_pressure(m, 1.01 * rho0, 1e3, 800.0), eos_pressure(m, 1.01 * rho0, 1e3));
  // Mie-Gruneisen: K = rho0 c0^2.
  m.expansion_coefficient = alpha;
  m.eos = EosKind::MieGruneisen;
  m.mg_sound_speed = 5328.0;
  m.mg_slope = 1.338;
  m.mg_gamma = 2.0;
  const double rc2 = rho0 * 5328.0 * 5328.0;
  EXPECT_NEAR(eos_pressure(m, rho0, 0.0, t_ref + 100.0), 3.0 * rc2 * alpha * 100.0, 1e-12 * 3.0 * rc2 * alpha * 100.0);
  EXPECT_NEAR(eos_pressure(m, 1.05 * rho0, 1e4, t_ref - 50.0),
              eos_pressure(m, 1.05 * rho0, 1e4) - 3.0 * rc2 * alpha * 50.0, 1e-12 * eos_pressure(m, 1.05 * rho0, 1e4));
}

TEST(MaterialValidation, RefusesNonPhysicalThermalAndJohnsonCookParameters) {
  auto expect_key = [](const Material& m, const std::string& key) {
    try {
      m.validate();
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key);
    }
  };
  auto with = [](Material m, auto change) {
    change(m);
    return m;
  };
  const Material al = seed_3_2();
  EXPECT_NO_THROW(al.validate());
  expect_key(with(al, [](Material& m) { m.taylor_quinney = -0.1; }), "taylor_quinney");
  expect_key(with(al, [](Material& m) { m.taylor_quinney = 1.1; }), "taylor_quinney");
  expect_key(with(al, [](Material& m) { m.expansion_coefficient = -1e-6; }), "expansion_coefficient");
  expect_key(with(al, [](Material& m) { m.expansion_coefficient = 2e-3; }), "expansion_coefficient");
  expect_key(with(al, [](Material& m) { m.thermal_softening = -1e-4; }), "thermal_softening");
  expect_key(with(al, [](Material& m) { m.thermal_softening = 1.0; }), "thermal_softening");
  expect_key(with(al, [](Material& m) { m.reference_temperature = 0.0; }), "reference_temperature");
  expect_key(with(al, [](Material& m) { m.melt_temperature = -1.0; }), "melt_temperature");
  expect_key(with(al, [](Material& m) { m.melt_temperature = 250.0; }), "melt_temperature");  // below T_ref
  expect_key(with(al, [](Material& m) { m.taylor_quinney = std::nan(""); }), "taylor_quinney");
  EXPECT_NO_THROW(with(al, [](Material& m) {
                    m.taylor_quinney = 1.0;
                    m.expansion_coefficient = 1e-3;
                    m.melt_temperature = 933.0;
                  }).validate());

  const Material jc = steel_4340();
  EXPECT_EQ(jc.yield_stress, 0.0);
  EXPECT_NO_THROW(jc.validate());  // the bilinear sigma_s is not required
  expect_key(with(jc, [](Material& m) { m.johnson_cook.a = 0.0; }), "johnson_cook.A");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.b = -1.0; }), "johnson_cook.B");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.n = 0.0; }), "johnson_cook.n");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.n = 2.5; }), "johnson_cook.n");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.c = -0.01; }), "johnson_cook.C");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.reference_strain_rate = 0.0; }),
             "johnson_cook.reference_strain_rate");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.m = 0.0; }), "johnson_cook.m");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.room_temperature = 0.0; }), "johnson_cook.room_temperature");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.melt_temperature = 293.0; }), "johnson_cook.melt_temperature");
  expect_key(with(jc, [](Material& m) { m.johnson_cook.melt_temperature = 0.0; }), "johnson_cook.melt_temperature");
  // The thermal keys are checked for Johnson-Cook too.
  expect_key(with(jc, [](Material& m) { m.taylor_quinney = 2.0; }), "taylor_quinney");
  // A bilinear material still needs sigma_s.
  expect_key(with(al, [](Material& m) { m.yield_stress = 0.0; }), "yield_stress");
}

TEST(ArtificialStress, ClosedForm2DMatchesEigenDecomposition) {
  // R = -eps sigma'/rho^2 on tensile principal values, 0 on compressive ones.
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-1e8, 1e8);
  const double eps = 0.3, rho = 2700.0;
  for (int i = 0; i < 1000; ++i) {
    Mat<2> s;
    s(0, 0) = u(gen);
    s(1, 1) = u(gen);
    s(0, 1) = s(1, 0) = u(gen);
    Eigen::SelfAdjointEigenSolver<Mat<2>> eig;
    eig.computeDirect(s);
    Vec<2> rp;
    for (int a = 0; a < 2; ++a) rp[a] = eig.eigenvalues()[a] > 0 ? -eps * eig.eigenvalues()[a] / (rho * rho) : 0.0;
    const Mat<2> expected = eig.eigenvectors() * rp.asDiagonal() * eig.eigenvectors().transpose();
    const Mat<2> got = artificial_stress_of<2>(s, rho, eps);
    ASSERT_NEAR((got - expected).norm(), 0.0, 1e-12 * (1e8 * eps / (rho * rho))) << s;
  }
  // Isotropic tension and pure compression.
  EXPECT_NEAR(artificial_stress_of<2>(Mat<2>::Identity() * 1e6, rho, eps)(0, 0), -eps * 1e6 / (rho * rho), 1e-15);
  EXPECT_EQ(artificial_stress_of<2>(-Mat<2>::Identity() * 1e6, rho, eps).norm(), 0.0);
  // 3D path: uniaxial tension along x.
  Mat<3> s3 = Mat<3>::Zero();
  s3(0, 0) = 2e6;
  s3(1, 1) = -1e6;
  EXPECT_NEAR(artificial_stress_of<3>(s3, rho, eps)(0, 0), -eps * 2e6 / (rho * rho), 1e-15);
  EXPECT_NEAR(artificial_stress_of<3>(s3, rho, eps)(1, 1), 0.0, 1e-15);
}
