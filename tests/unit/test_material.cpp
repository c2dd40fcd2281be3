// Constitutive model: J2 radial return against the closed-form bilinear curves in
// uniaxial stress and pure shear, Jaumann objectivity, EOS, parameter validation.
#include <gtest/gtest.h>

#include <cmath>

#include "mechanics/material.hpp"
#include "sph/errors.hpp"

using namespace thermosph;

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
