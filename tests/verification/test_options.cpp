// The optional mechanics steps do what they claim: density summation, XSPH,
// artificial heat flux, the repulsive wall, Mie-Gruneisen, and every kernel
// running the seed's bar-on-wall case stably.
#include <gtest/gtest.h>

#include <cmath>

#include "mechanics/passes.hpp"
#include "test_support.hpp"

using namespace thermosph;
using thermosph::testing::Simulation;

namespace {
std::string bar(const std::string& extra, bool wall = true) {
  return thermosph::testing::elastic_bar_on_wall(-30.0, extra, wall);
}
double max_drift(Simulation& sim, double until) {
  double worst = 0.0;
  while (sim.state.time < until) {
    sim.step();
    worst = std::max(worst, std::abs(energy_report(sim.state).drift));
  }
  return worst;
}
double mean_vx(const Simulation& sim) {
  const auto& v = sim.state.particles.get<Field::Velocity>();
  double s = 0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) s += v[j][0];
  return s / sim.state.particles.real_count();
}
}  // namespace

TEST(Options, DensitySummationGivesRho0InTheInteriorAndADeficitAtTheSurface) {
  Simulation sim(bar("[mechanics]\ndensity = \"summation\"\n"));
  density_summation(sim.state);
  const auto& rho = sim.state.particles.get<Field::Density>();
  const auto& x = sim.state.particles.get<Field::Position>();
  double interior = 0.0, surface = 1e9;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) {
    const bool inside = x[j][0] > 6e-4 && x[j][0] < 9.4e-3 && std::abs(x[j][1]) < 4e-4;
    if (inside) interior = std::max(interior, std::abs(rho[j] / 2700.0 - 1.0));
    if (std::abs(x[j][1]) > 8.5e-4) surface = std::min(surface, rho[j] / 2700.0);
  }
  EXPECT_LT(interior, 1e-2);  // lattice kernel sum at h = 1.3 dx: < 1%
  EXPECT_LT(surface, 0.85);   // the free-surface deficit the continuity default avoids
  // And a run with it stays stable and bounces.
  max_drift(sim, 6e-6);
  EXPECT_GT(mean_vx(sim), 0.0);
}

TEST(Options, XsphConservesMomentumAndSmoothsVelocity) {
  Simulation sim(bar("[mechanics]\nxsph = 0.5\n", false));
  // XSPH moves particles with a symmetric pairwise correction: sum_j m_j (v^_j - v_j) = 0.
  auto& v = sim.state.particles.get<Field::Velocity>();
  for (int j = 0; j < sim.state.particles.real_count(); ++j) v[j][1] = (j % 2 ? 1.0 : -1.0) * 5.0;  // noisy field
  xsph_velocity(sim.state);
  const auto& vx = sim.state.particles.get<Field::XsphVelocity>();
  const auto& m = sim.state.particles.get<Field::Mass>();
  Vec<2> dp = Vec<2>::Zero();
  double noise_before = 0.0, noise_after = 0.0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) {
    dp += m[j] * (vx[j] - v[j]);
    noise_before += std::abs(v[j][1]);
    noise_after += std::abs(vx[j][1]);
  }
  EXPECT_LT(dp.norm(), 1e-12 * m[0] * 5.0 * sim.state.particles.real_count());
  EXPECT_LT(noise_after, 0.9 * noise_before);
}

TEST(Options, ArtificialHeatFluxConservesEnergyAndDiffusesIt) {
  // No wall: a mirror exchanges energy with its parent's image, so only a
  // wall-free set conserves sum m e exactly.
  Simulation sim(bar("[mechanics.artificial_heat]\ng1 = 0.1\ng2 = 1.0\n", false));
  auto& e = sim.state.particles.get<Field::InternalEnergy>();
  const auto& m = sim.state.particles.get<Field::Mass>();
  const int n = sim.state.particles.real_count();
  for (int j = 0; j < n; ++j) e[j] = j < n / 2 ? 1000.0 : 0.0;
  double total0 = 0.0, spread0 = 0.0;
  for (int j = 0; j < n; ++j) {
    total0 += m[j] * e[j];
    spread0 += std::abs(e[j] - 500.0);
  }
  sim.state.dt = 1e-8;
  for (int i = 0; i < 50; ++i) artificial_heat_flux(sim.state);
  double total = 0.0, spread = 0.0;
  for (int j = 0; j < n; ++j) {
    total += m[j] * e[j];
    spread += std::abs(e[j] - 500.0);
  }
  EXPECT_NEAR(total / total0, 1.0, 1e-13);  // pairwise antisymmetric
  EXPECT_LT(spread, spread0);
}

TEST(Options, RepulsiveWallStopsAndReturnsTheBar) {
  std::string scene = bar("");
  scene.replace(scene.find("normal = [1.0, 0.0]\n"), std::string("normal = [1.0, 0.0]\n").size(),
                "normal = [1.0, 0.0]\nkind = \"repulsive\"\n");
  Simulation sim(scene);
  const double drift = max_drift(sim, 6e-6);
  const auto& x = sim.state.particles.get<Field::Position>();
  double min_x = 1e9;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) min_x = std::min(min_x, x[j][0]);
  EXPECT_GT(min_x, 0.0);         // nobody crossed the wall
  EXPECT_GT(mean_vx(sim), 5.0);  // it bounced
  // The wall's work is minus the change of the energy its LJ potential stores (exact for a
  // conservative force): measured 6.9e-4, the leapfrog's error through the contact.
  EXPECT_LT(drift, 2e-3);
  std::printf("repulsive wall: max energy drift %.2e\n", drift);
}

TEST(Options, MieGruneisenBarReboundsLikeTheLinearEos) {
  // At 30 m/s the compression is ~0.5%: Mie-Gruneisen (rho0 c0^2 = 76.6 GPa) and the
  // linear EOS (K = 67.5 GPa) give an elastic rebound of nearly the same speed.
  const std::string mg = "\n[material.mie_gruneisen]\nc0 = 5328.0\ns = 1.338\ngamma0 = 2.0\n";
  std::string scene = bar("");
  scene.replace(scene.find("tangent_modulus = 0.0\n"), std::string("tangent_modulus = 0.0\n").size(),
                "tangent_modulus = 0.0\neos = \"mie_gruneisen\"" + mg);
  Simulation sim(scene), linear(bar(""));
  max_drift(sim, 6e-6);
  max_drift(linear, 6e-6);
  EXPECT_GT(mean_vx(sim), 5.0);
  EXPECT_NEAR(mean_vx(sim) / mean_vx(linear), 1.0, 0.1);
  std::printf("rebound speed: Mie-Gruneisen %.2f m/s, linear %.2f m/s\n", mean_vx(sim), mean_vx(linear));
}

TEST(Options, EveryKernelRunsTheBarImpactStably) {
  for (const char* k :
       {"cubic_spline", "quadratic_spline", "gaussian", "super_gaussian", "wendland_c2", "wendland_c4"}) {
    Simulation sim(bar(std::string("[sph]\nkernel = \"") + k + "\"\n"));
    const double drift = max_drift(sim, 6e-6);
    EXPECT_LT(drift, 1e-2) << k;
    EXPECT_GT(mean_vx(sim), 5.0) << k;
  }
}
