// The total-Lagrangian scheme (mechanics/total_lagrangian.hpp): the deformation gradient
// exact for every affine motion (free surfaces included), pair forces that conserve
// momentum and vanish inside a uniformly stressed body, the energy balance, and the
// elastic bar's wave speed (its free ringing and its contact time on a wall).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "io/atomic_file.hpp"
#include "mechanics/body_shape.hpp"
#include "mechanics/passes.hpp"
#include "mechanics/total_lagrangian.hpp"
#include "sph/errors.hpp"
#include "sph/kernels.hpp"
#include "test_support.hpp"

using namespace thermosph;
using thermosph::testing::Simulation;

namespace {

constexpr double kBarSpeed = 5351.0;  // sqrt(E / (rho (1 - nu^2))), plane strain, m/s
constexpr double kLength = 0.010;     // the test bar (test_support.hpp: 10 mm x 2 mm, 50 x 10)

/// The test bar in the total-Lagrangian scheme, on a wall at x = 0 (repulsive unless
/// `kind` says otherwise) or free.
std::string tl_bar(double speed, const std::string& extra, bool wall, const std::string& mechanics = "",
                   const std::string& kind = "repulsive") {
  const std::string head = "[mechanics]\nformulation = \"total_lagrangian\"\n" + mechanics + "\n";
  const std::string repulsive =
      wall ? "[[wall]]\nkind = \"" + kind + "\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n" : "";
  return thermosph::testing::bar_on_wall(speed, thermosph::testing::elastic_material(), head + extra + repulsive,
                                         /*wall=*/false);
}

double max_abs(const Mat<2>& m) { return m.cwiseAbs().maxCoeff(); }

}  // namespace

TEST(TotalLagrangian, DeformationGradientIsExactForEveryAffineMotionFreeSurfacesIncluded) {
  Simulation sim(tl_bar(0.0, "", false));
  auto& p = sim.state.particles;
  const int n = p.real_count();
  const auto& x0 = p.get<Field::ReferencePosition>();
  auto& x = p.get<Field::Position>();
  auto& v = p.get<Field::Velocity>();
  // A stretch, shear and rotation (det G = 1.09) and a velocity gradient of all four parts.
  Mat<2> G, H;
  G << 1.2, 0.3, -0.1, 0.9;
  H << 1e3, -2e3, 5e2, 3e3;
  const Vec<2> shift(1e-3, -2e-3), drift(4.0, -1.0);
  for (int j = 0; j < n; ++j) {
    x[j] = G * x0[j] + shift;
    v[j] = H * x0[j] + drift;
  }
  total_lagrangian_deformation(sim.state);
  const auto& F = p.get<Field::DeformationGradient>();
  const auto& L = p.get<Field::VelocityGradient>();
  const auto& rho = p.get<Field::Density>();
  const Mat<2> L_exact = H * G.inverse();  // Fdot = H, L = Fdot F^-1
  double worst_f = 0.0, worst_l = 0.0, worst_rho = 0.0;
  for (int j = 0; j < n; ++j) {  // every particle: the corners have a quarter of a kernel
    worst_f = std::max(worst_f, max_abs(F[j] - G));
    worst_l = std::max(worst_l, max_abs(L[j] - L_exact) / max_abs(L_exact));
    worst_rho = std::max(worst_rho, std::abs(rho[j] * G.determinant() / 2700.0 - 1.0));
  }
  EXPECT_LT(worst_f, 1e-12);
  EXPECT_LT(worst_l, 1e-12);
  EXPECT_LT(worst_rho, 1e-12);
}

TEST(TotalLagrangian, PairForcesConserveMomentumAndVanishInsideAUniformlyStressedBody) {
  Simulation sim(tl_bar(0.0, "[mechanics.artificial_viscosity]\nalpha = 0.0\nbeta = 0.0\n", false));
  auto& p = sim.state.particles;
  const int n = p.real_count();
  const auto& x0 = p.get<Field::ReferencePosition>();
  auto& x = p.get<Field::Position>();
  auto& S = p.get<Field::DeviatoricStress>();
  auto& pressure = p.get<Field::Pressure>();
  const auto& m = p.get<Field::Mass>();
  const auto& a = p.get<Field::Acceleration>();
  // Random positions (5% of the spacing) and stresses: the pair sums cancel exactly.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int j = 0; j < n; ++j) {
    x[j] = x0[j] + Vec<2>(u(rng), u(rng)) * 0.05 * 2e-4;
    S[j].setZero();
    S[j](0, 0) = 1e8 * u(rng);
    S[j](1, 1) = 1e8 * u(rng);
    S[j](2, 2) = -S[j](0, 0) - S[j](1, 1);
    S[j](0, 1) = S[j](1, 0) = 1e8 * u(rng);
    pressure[j] = 1e8 * u(rng);
  }
  total_lagrangian_deformation(sim.state);
  total_lagrangian_forces(sim.state);
  Vec<2> momentum_rate = Vec<2>::Zero();
  double scale = 0.0;
  for (int j = 0; j < n; ++j) {
    momentum_rate += m[j] * a[j];
    scale += m[j] * a[j].norm();
  }
  EXPECT_LT(momentum_rate.norm(), 1e-13 * scale);
  // A uniform stress on the undeformed lattice (hourglass control idle: x = X): no force
  // on any particle whose kernel stays inside the body, a traction on the surface rows.
  for (int j = 0; j < n; ++j) {
    x[j] = x0[j];
    S[j].setZero();
    S[j](0, 0) = 2e8;
    S[j](1, 1) = -1e8;
    S[j](2, 2) = -1e8;
    S[j](0, 1) = S[j](1, 0) = 5e7;
    pressure[j] = -3e7;
  }
  total_lagrangian_deformation(sim.state);
  total_lagrangian_forces(sim.state);
  // Deep: two supports from every surface, so that neither j's kernel nor its neighbours'
  // (whose shape matrices M_k enter the pair force) reach the surface.
  const double reach = 2.0 * 2.0 * 1.3 * 2e-4;
  double inner = 0.0, surface = 0.0;
  for (int j = 0; j < n; ++j) {
    const bool deep = x0[j][0] > reach && x0[j][0] < kLength - reach && std::abs(x0[j][1]) < 0.001 - reach;
    (deep ? inner : surface) = std::max(deep ? inner : surface, a[j].norm());
  }
  EXPECT_GT(surface, 1e8);  // m/s^2: sigma / (rho dp) ~ 2e8 / (2700 x 2e-4) = 4e8
  EXPECT_LT(inner, 1e-9 * surface);
}

namespace {

struct Ringing {
  double period = 0.0, worst_drift = 0.0, kinetic_kept = 0.0;
};

// The free-free bar's first axial mode v_x = V cos(pi X / L), V = 5 m/s (strain 1e-3),
// without viscosity, for `periods` periods of 2L/c_bar.
Ringing ring(const std::string& mechanics, double periods) {
  Simulation sim(tl_bar(0.0, "[mechanics.artificial_viscosity]\nalpha = 0.0\nbeta = 0.0\n", false, mechanics));
  auto& v = sim.state.particles.get<Field::Velocity>();
  const auto& x0 = sim.state.particles.get<Field::ReferencePosition>();
  const int n = sim.state.particles.real_count();
  for (int j = 0; j < n; ++j) v[j][0] = 5.0 * std::cos(M_PI * x0[j][0] / kLength);
  initialise_mechanics(sim.state);
  const double period = 2.0 * kLength / kBarSpeed;
  int left = 0;  // the total-Lagrangian state never reorders its rows
  for (int j = 0; j < n; ++j)
    if (x0[j][0] < x0[left][0] || (x0[j][0] == x0[left][0] && std::abs(x0[j][1]) < std::abs(x0[left][1]))) left = j;
  std::vector<double> crossings;
  double last = 5.0;
  Ringing r;
  const double e0 = sim.state.energy.initial_total;
  while (sim.state.time < periods * period) {
    sim.step();
    const double now = v[left][0];
    if ((now > 0.0) != (last > 0.0)) crossings.push_back(sim.state.time);
    last = now;
    const EnergyReport e = energy_report(sim.state);
    r.worst_drift = std::max(r.worst_drift, std::abs(e.drift));
    if (sim.state.time > (periods - 1.0) * period) r.kinetic_kept = std::max(r.kinetic_kept, e.kinetic / e0);
  }
  if (crossings.size() >= 3) r.period = 2.0 * (crossings.back() - crossings.front()) / (crossings.size() - 1) / period;
  return r;
}

}  // namespace

TEST(TotalLagrangian, FreeBarRingsAtTheBarSpeedWithTheBalanceClosed) {
  // No viscosity, no hourglass control (the default): nothing takes energy out, the
  // reference sums conserve it exactly in time-continuous form, so the balance holds to the
  // leapfrog's error and the mode keeps its amplitude. Measured: period 1.0053 T (the
  // discrete bar is slightly soft), worst drift 1.4e-4, 99.6% of the kinetic peak kept.
  const Ringing r = ring("", 20.0);
  EXPECT_NEAR(r.period, 1.0, 0.01);
  EXPECT_LT(r.worst_drift, 1e-3);
  EXPECT_GT(r.kinetic_kept, 0.99);
  // Hourglass control on: the same period, but its work, taken with v^{n+1/2}, unbalances
  // the ledger (measured 3.1% at alpha = 1), the limitation TotalLagrangianOptions states.
  const Ringing hg = ring("hourglass = 1.0", 20.0);
  EXPECT_NEAR(hg.period, r.period, 0.002);
  EXPECT_GT(hg.worst_drift, 10.0 * r.worst_drift);
}

namespace {

struct Impact {
  double contact = 0.0, worst_drift = 0.0, kinetic_after = 0.0;
};

// 50 m/s onto the wall (repulsive or kinematic), no viscosity; in contact while the wall
// pushes: the repulsive wall particles nearer than its r0, the kinematic wall those it
// holds at half a spacing (0.1 mm).
Impact impact(const std::string& mechanics, const std::string& kind = "repulsive") {
  Simulation sim(tl_bar(-50.0, "[mechanics.artificial_viscosity]\nalpha = 0.0\nbeta = 0.0\n", true, mechanics, kind));
  const auto& x = sim.state.particles.get<Field::Position>();
  const double range = kind == "repulsive" ? sim.state.walls[0].range : 0.5 * kLength / 50 * (1.0 + 1e-9);
  const int n = sim.state.particles.real_count();
  double start = -1.0, end = -1.0;
  Impact r;
  while (sim.state.time < 1.5 * 2.0 * kLength / kBarSpeed) {
    sim.step();
    bool touching = false;
    for (int j = 0; j < n; ++j) touching |= x[j][0] < range;
    if (touching && start < 0.0) start = sim.state.time - sim.state.dt;
    if (touching) end = sim.state.time;
    r.worst_drift = std::max(r.worst_drift, std::abs(energy_report(sim.state).drift));
  }
  r.contact = end - start;
  r.kinetic_after = energy_report(sim.state).kinetic / sim.state.energy.initial_total;
  return r;
}

}  // namespace

TEST(TotalLagrangian, ElasticImpactOnAWallLastsTwoLengthsOverTheBarSpeedAndRebounds) {
  // The exact 1D contact time is 2L/c_bar = 3.74 us; the bar leaves with its kinetic
  // energy but for what stays in its vibration. Measured (cfl 0.3 as in the scene
  // default): contact 3.92 us, +4.9% (the repulsive wall is a spring in series with the
  // bar, its force rising over half a spacing), 96.1% of the energy leaves as kinetic,
  // worst drift 2.1e-4; at cfl 0.1 3.90 us and 4.1e-5: the leapfrog's error, closing with
  // dt. (The wall's work is minus the change of its stored energy; booked as power times
  // dt it left 1.1% / 0.36% open.) The updated-Lagrangian scheme without viscosity and
  // artificial stress goes unstable in the same run: the tensile instability.
  const Impact coarse = impact(""), fine = impact("cfl = 0.1");
  const double exact = 2.0 * kLength / kBarSpeed;
  EXPECT_NEAR(coarse.contact / exact, 1.0, 0.06);
  EXPECT_NEAR(fine.contact / exact, 1.0, 0.06);
  EXPECT_GT(coarse.kinetic_after, 0.95);
  EXPECT_LT(coarse.worst_drift, 1e-3);
  EXPECT_LT(fine.worst_drift, 0.5 * coarse.worst_drift);
}

TEST(TotalLagrangian, ElasticImpactOnAKinematicWallLastsTwoLengthsOverTheBarSpeed) {
  // The kinematic wall (a unilateral velocity constraint, no spring): the face stops where
  // it meets the wall and leaves when its stress pulls it away, so the contact time is the
  // bar's own 2L/c, not the repulsive wall's (a spring in series with the bar). What the
  // capture of the face layer takes (its kinetic energy, 1/50 of the impact's here) is the
  // wall's work, so the balance closes. Measured: 3.806 us against 2L/c 3.738 (+1.8%; the
  // repulsive wall 3.92, +4.9%), at cfl 0.1 3.818; 93.7% of the energy leaves as kinetic
  // (2% taken by the capture); worst drift 7.5e-4, at cfl 0.1 1.3e-4.
  const Impact coarse = impact("", "kinematic"), fine = impact("cfl = 0.1", "kinematic"), spring = impact("");
  const double exact = 2.0 * kLength / kBarSpeed;
  std::printf(
      "TL kinematic wall: contact %.3f us (cfl 0.1: %.3f; repulsive %.3f) against 2L/c %.3f, kinetic after %.3f, "
      "drift %.2e / %.2e\n",
      1e6 * coarse.contact, 1e6 * fine.contact, 1e6 * spring.contact, 1e6 * exact, coarse.kinetic_after,
      coarse.worst_drift, fine.worst_drift);
  EXPECT_NEAR(coarse.contact / exact, 1.0, 0.03);
  EXPECT_NEAR(fine.contact / exact, 1.0, 0.03);
  EXPECT_LT(coarse.contact, spring.contact - 0.02 * exact);
  EXPECT_GT(coarse.kinetic_after, 0.9);
  EXPECT_LT(coarse.worst_drift, 1e-3);
  EXPECT_LT(fine.worst_drift, 0.5 * coarse.worst_drift);
}

TEST(KinematicWall, NoParticleCrossesItAt1000MetresPerSecondInEitherScheme) {
  // bar_wall_ul and bar_wall_tl on a kinematic wall at 1000 m/s (where the repulsive wall is
  // broken through), 1200 particles, 5 us: no particle comes nearer the wall than half a
  // spacing at any step, every value stays finite, the balance closes (the capture's loss
  // is the wall's work). Measured at 4800 particles, bar_wall_tl, 10 us: 50 / 200 / 500 /
  // 1000 m/s all complete, drift 0.03-0.13%, viscous share 0.03 / 0.17 / 0.53 / 1.37%,
  // the capture 0.9-1.0% of the impact energy.
  for (const char* name : {"bar_wall_ul", "bar_wall_tl"}) {
    std::string text = read_file_text(std::string(THERMOSPH_CASES_DIR) + "/" + name + ".toml");
    const std::string kind =
        text.find("kind = \"repulsive\"") != std::string::npos ? "kind = \"repulsive\"" : "kind = \"ghost\"";
    text.replace(text.find(kind), kind.size(), "kind = \"kinematic\"");
    Simulation sim(text, {"sph.resolution=0.5", "body.0.velocity=[-1000.0, 0.0]"});
    const double half_spacing = 0.5 * sim.state.bodies[0].spacing[0];
    const auto& x = sim.state.particles.get<Field::Position>();
    double nearest = 1.0, worst_drift = 0.0;
    EXPECT_NO_THROW(while (sim.state.time < 5e-6) {
      sim.step();
      for (int j = 0; j < sim.state.particles.real_count(); ++j) nearest = std::min(nearest, x[j][0]);
      worst_drift = std::max(worst_drift, std::abs(energy_report(sim.state).drift));
    }) << name;
    for (int j = 0; j < sim.state.particles.real_count(); ++j) ASSERT_TRUE(x[j].allFinite());
    const double capture = -sim.state.energy.wall_work / sim.state.energy.initial_total;
    std::printf("%s on a kinematic wall at 1000 m/s: nearest %.6f of half a spacing, drift %.2e, capture %.4f\n", name,
                nearest / half_spacing, worst_drift, capture);
    EXPECT_GE(nearest, half_spacing * (1.0 - 1e-9)) << name;
    EXPECT_LT(worst_drift, 2e-2) << name;  // measured 8.2e-3 (bar_wall), 2.5e-3 (bar_wall_tl)
    // The face column (1 of 60) is stopped whole: at least its kinetic energy (measured 0.0195, 0.0198).
    EXPECT_GT(capture, 1.0 / 60.0) << name;
    EXPECT_LT(capture, 0.05) << name;
  }
}

namespace {

// The seed's case-3.2 aluminium with thermal data (testing::coupled_bar) at 100 m/s onto
// the repulsive wall, total-Lagrangian, switch with no floor; conduction on unless `adiabatic`.
/// A coupled run's ledger: kinetic + elastic (from the stress) + thermal + cold work -
/// wall work, to be the initial energy.
struct Ledger {
  double kinetic, elastic, balance, initial;
  HeatLedger heat;
};
Ledger ledger_of(const thermosph::testing::CoupledSimulation& sim) {
  const auto [kinetic, elastic] = thermosph::testing::kinetic_and_elastic_energy(sim.state);
  const HeatLedger l = sim.coupling->ledger();
  return {kinetic, elastic, kinetic + elastic + l.thermal + l.cold_work - sim.state.energy.wall_work,
          sim.state.energy.initial_total, l};
}

std::string tl_coupled_bar(bool adiabatic) {
  return thermosph::testing::coupled_bar(
      -100.0, "",
      "[mechanics]\nformulation = \"total_lagrangian\"\n[mechanics.artificial_viscosity]\n"
      "switch = \"morris_monaghan\"\nalpha_min = 0.0\n",
      adiabatic, "[[wall]]\nkind = \"repulsive\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n");
}

}  // namespace

TEST(TotalLagrangian, CoupledImpactHeatsByTaylorQuinneyAndItsLedgerCloses) {
  // Adiabatic: c (T - T0) = beta W_p + W_visc per particle, to round-off (the same
  // per-step increments on both sides), as in the updated-Lagrangian scheme.
  {
    thermosph::testing::CoupledSimulation sim(tl_coupled_bar(true));
    sim.run_until(5e-6);
    const auto& p = sim.state.particles;
    const auto& t = p.get<Field::Temperature>();
    const auto& wp = p.get<Field::PlasticWork>();
    const auto& wv = p.get<Field::ViscousWork>();
    double max_rise = 0.0;
    for (int j = 0; j < p.real_count(); ++j) {
      EXPECT_NEAR(t[j] - 293.15, (0.9 * wp[j] + wv[j]) / 896.0, 1e-12 * 293.15 + 1e-10 * t[j]) << "row " << j;
      max_rise = std::max(max_rise, t[j] - 293.15);
    }
    EXPECT_GT(max_rise, 5.0);
  }
  // Conducting (its list and kernels in the current configuration, built for it):
  // kinetic + elastic (from the stress) + thermal + cold work - wall work = initial.
  thermosph::testing::CoupledSimulation sim(tl_coupled_bar(false));
  ASSERT_TRUE(sim.coupling->conducting());
  sim.run_until(1e-5);
  const auto [kinetic, elastic, balance, initial, l] = ledger_of(sim);
  std::printf("TL coupled ledger: kinetic %.3f + elastic %.3f + thermal %.3f + cold %.3f - wall %.3g = %.3f of %.3f\n",
              kinetic, elastic, l.thermal, l.cold_work, sim.state.energy.wall_work, balance, initial);
  EXPECT_GT(l.conduction_intervals, 5);
  EXPECT_NEAR(l.thermal, l.plastic_heat + l.viscous_heat, 1e-6 * l.thermal);  // conduction conserves heat
  EXPECT_NEAR(balance, initial, 0.01 * initial);
  EXPECT_GT(l.thermal, 0.3 * initial);
}

TEST(TotalLagrangian, TwoMirrorBodiesMeetAsOneMeetsAWallOnTheMirrorPlane) {
  // Two identical elastic-plastic bars head-on at 50 m/s each, against the left one alone
  // at 50 m/s on a repulsive wall at the contact plane: the pair law is the wall's taken
  // half-way (mechanics/total_lagrangian.hpp), so the motions agree to round-off, and
  // momentum is exact (pair forces).
  const std::string material = thermosph::testing::seed_aluminium_material();
  const std::string head = "[scene]\nend_time = 4e-6\n[mechanics]\nformulation = \"total_lagrangian\"\n" + material;
  const std::string left =
      "[[body]]\nname = \"left\"\nmaterial = \"al\"\nmin = [-0.004, -0.001]\nsize = [0.004, 0.002]\n"
      "cells = [20, 10]\nvelocity = [50.0, 0.0]\n";
  const std::string right =
      "[[body]]\nname = \"right\"\nmaterial = \"al\"\nmin = [0.0, -0.001]\nsize = [0.004, 0.002]\n"
      "cells = [20, 10]\nvelocity = [-50.0, 0.0]\n";
  const std::string wall = "[[wall]]\nkind = \"repulsive\"\npoint = [0.0, 0.0]\nnormal = [-1.0, 0.0]\n";
  Simulation pair(head + left + right), half(head + left + wall);
  double worst_momentum = 0.0, worst_drift = 0.0;
  while (pair.state.time < 4e-6) {
    pair.step();
    Vec<2> momentum = Vec<2>::Zero();
    const auto& v = pair.state.particles.get<Field::Velocity>();
    const auto& m = pair.state.particles.get<Field::Mass>();
    for (int j = 0; j < pair.state.particles.real_count(); ++j) momentum += m[j] * v[j];
    worst_momentum = std::max(worst_momentum, momentum.norm());
    worst_drift = std::max(worst_drift, std::abs(energy_report(pair.state).drift));
  }
  while (half.state.step < pair.state.step) half.step();
  // The contact's stored energy is the wall's, twice: the two balances are the same.
  const double drift_pair = energy_report(pair.state).drift, drift_half = energy_report(half.state).drift;
  const auto& xp = pair.state.particles.get<Field::Position>();
  const auto& xh = half.state.particles.get<Field::Position>();
  const auto& ep = pair.state.particles.get<Field::EffectivePlasticStrain>();
  const auto& eh = half.state.particles.get<Field::EffectivePlasticStrain>();
  double worst_x = 0.0, worst_eps = 0.0, peak = 0.0;
  for (int j = 0; j < half.state.particles.real_count(); ++j) {  // the left body's rows come first in both
    worst_x = std::max(worst_x, (xp[j] - xh[j]).norm());
    worst_eps = std::max(worst_eps, std::abs(ep[j] - eh[j]));
    peak = std::max(peak, eh[j]);
  }
  const double m_total = 2.0 * 2700.0 * 0.004 * 0.002, scale = m_total * 50.0;
  std::printf(
      "TL contact: |x pair - x half| %.2e m, |eps| %.2e (peak %.3f), momentum %.2e of %.2e, drift %.3e (half %.3e), "
      "worst %.2e\n",
      worst_x, worst_eps, peak, worst_momentum, scale, drift_pair, drift_half, worst_drift);
  EXPECT_GT(peak, 0.01);  // the faces yielded: the test compares plastic flow, not rest
  EXPECT_LT(worst_x, 1e-12);
  EXPECT_LT(worst_eps, 1e-9 * peak);
  EXPECT_LT(worst_momentum, 1e-12 * scale);
  EXPECT_NEAR(drift_pair, drift_half, 1e-9);
  EXPECT_LT(worst_drift, 5e-3);  // measured: worst 1.4e-3 during the contact, 5.0e-4 at 4 us, the half's too
}

TEST(TotalLagrangian, ThreeDimensionalBlockHasTheExactFAndReboundsFromAWall) {
  // The same templates on MechanicsState<3>: F exact for an affine map of a 3D block
  // (corners and edges included), then the elastic block at 50 m/s onto a repulsive
  // wall rebounds with the balance closed.
  const std::string scene = R"([scene]
geometry = "3d"
end_time = 1e-5
[mechanics]
formulation = "total_lagrangian"
[mechanics.artificial_viscosity]
switch = "morris_monaghan"
alpha_min = 0.0
[[body]]
name = "block"
material = "al"
min = [0.0, -0.0005, -0.0005]
size = [0.002, 0.001, 0.001]
cells = [16, 8, 8]
velocity = [-50.0, 0.0, 0.0]
[[wall]]
kind = "repulsive"
point = [0.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]
)" + thermosph::testing::elastic_material();
  {
    thermosph::testing::Simulation3 sim(scene);
    auto& p = sim.state.particles;
    const auto& x0 = p.get<Field::ReferencePosition>();
    auto& x = p.get<Field::Position>();
    Mat<3> G;
    G << 1.1, 0.2, -0.1, 0.05, 0.95, 0.3, -0.2, 0.1, 1.05;
    for (int j = 0; j < p.real_count(); ++j) x[j] = G * x0[j];
    total_lagrangian_deformation(sim.state);
    const auto& F = p.get<Field::DeformationGradient>();
    double worst = 0.0;
    for (int j = 0; j < p.real_count(); ++j) worst = std::max(worst, (F[j] - G).cwiseAbs().maxCoeff());
    EXPECT_LT(worst, 1e-12);
  }
  thermosph::testing::Simulation3 sim(scene);
  const double e0 = sim.state.energy.initial_total;
  double worst_drift = 0.0;
  while (sim.state.time < 2.5 * 2.0 * 0.002 / 5351.0) {  // 2.5 contact times of the 1D bar
    sim.step();
    worst_drift = std::max(worst_drift, std::abs(energy_report(sim.state).drift));
  }
  const auto& v = sim.state.particles.get<Field::Velocity>();
  const auto& m = sim.state.particles.get<Field::Mass>();
  double momentum = 0.0, mass = 0.0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) {
    momentum += m[j] * v[j][0];
    mass += m[j];
  }
  const double kinetic = energy_report(sim.state).kinetic;
  // Measured: 45.4 m/s back, worst drift 7.2e-4.
  std::printf("TL 3D: rebound %.2f m/s, kinetic %.4g of %.4g J, worst drift %.2e\n", momentum / mass, kinetic, e0,
              worst_drift);
  EXPECT_GT(momentum / mass, 40.0);  // it left the wall at most of its speed
  EXPECT_GT(kinetic, 0.8 * e0);
  EXPECT_LT(worst_drift, 1e-3);
}

namespace {

/// The row of `whole` whose particle started where row j of `part` did (within `tolerance`
/// m), or -1.
template <int D>
int matching_row(const MechanicsState<D>& part, const MechanicsState<D>& whole, int j, double tolerance) {
  const auto& x0p = part.particles.template get<Field::ReferencePosition>();
  const auto& x0w = whole.particles.template get<Field::ReferencePosition>();
  for (int k = 0; k < whole.particles.real_count(); ++k)
    if ((x0w[k] - x0p[j]).norm() < tolerance) return k;
  return -1;
}

/// The largest distance between each particle of `part` and the particle of `whole` that
/// started at the same place, relative to `scale`.
template <int D>
double worst_mismatch(const MechanicsState<D>& part, const MechanicsState<D>& whole, double scale) {
  const auto& xp = part.particles.template get<Field::Position>();
  const auto& xw = whole.particles.template get<Field::Position>();
  double worst = 0.0;
  for (int j = 0; j < part.particles.real_count(); ++j) {
    const int match = matching_row(part, whole, j, 1e-3 * scale);
    if (match < 0) return 1e300;
    worst = std::max(worst, (xp[j] - xw[match]).norm() / scale);
  }
  return worst;
}

}  // namespace

TEST(TotalLagrangian, SymmetryPlanesMakeTheHalfAndTheQuarterMoveAsTheWhole) {
  // An elastic-plastic block with a velocity field odd about x = 0 (and y = 0 in 3D),
  // v = 50 m/s sin(pi x / L): the whole block against its half behind a symmetry plane
  // (2D) and its quarter behind two (3D, whose edge images go through both planes). The
  // images are the mirrored parents, so the parts follow the whole to round-off; the
  // flow yields (the comparison is of plastic motion).
  const std::string material = thermosph::testing::seed_aluminium_material();
  const std::string head = "[scene]\nend_time = 1e-5\n[mechanics]\nformulation = \"total_lagrangian\"\n" + material;
  auto odd_velocity = [](auto& sim, double length) {  // v_x (2D), v_x and v_y (3D) odd in x, y
    auto& v = sim.state.particles.template get<Field::Velocity>();
    const auto& x0 = sim.state.particles.template get<Field::ReferencePosition>();
    const int odd_axes = x0[0].size() == 3 ? 2 : 1;
    for (int j = 0; j < sim.state.particles.real_count(); ++j)
      for (int a = 0; a < odd_axes; ++a) v[j][a] = 50.0 * std::sin(M_PI * x0[j][a] / length);
    initialise_mechanics(sim.state);
  };
  {
    Simulation whole(head +
                     "[[body]]\nname = \"b\"\nmaterial = \"al\"\nmin = [-0.004, -0.001]\nsize = [0.008, 0.002]\n"
                     "cells = [40, 10]\n");
    Simulation half(head +
                    "[[body]]\nname = \"b\"\nmaterial = \"al\"\nmin = [0.0, -0.001]\nsize = [0.004, 0.002]\n"
                    "cells = [20, 10]\n" +
                    thermosph::testing::symmetry_wall("[0.0, 0.0]", "[1.0, 0.0]"));
    odd_velocity(whole, 0.008);
    odd_velocity(half, 0.008);
    for (int i = 0; i < 200; ++i) {
      whole.step();
      half.step();
    }
    const auto& eps = half.state.particles.get<Field::EffectivePlasticStrain>();
    const double peak = *std::max_element(eps.begin(), eps.begin() + half.state.particles.real_count());
    const double mismatch = worst_mismatch(half.state, whole.state, 0.008);
    // The plane transmits no power (an image pair's force is normal to it): the half's
    // relative balance is the whole's.
    const double drift_half = energy_report(half.state).drift, drift_whole = energy_report(whole.state).drift;
    std::printf("TL half: mismatch %.2e of 8 mm after 200 steps, peak eps_p %.3f, drift %.3e (whole %.3e)\n", mismatch,
                peak, drift_half, drift_whole);
    EXPECT_GT(peak, 0.01);
    EXPECT_LT(mismatch, 1e-12);
    EXPECT_NEAR(drift_half, drift_whole, 1e-9);
  }
  const std::string head3 =
      "[scene]\ngeometry = \"3d\"\nend_time = 1e-5\n[mechanics]\nformulation = "
      "\"total_lagrangian\"\n" +
      material;
  thermosph::testing::Simulation3 whole(head3 +
                                        "[[body]]\nname = \"b\"\nmaterial = \"al\"\nmin = [-0.0015, -0.0015, "
                                        "0.0]\nsize = [0.003, 0.003, 0.001]\ncells = [12, 12, 4]\n");
  thermosph::testing::Simulation3 quarter(
      head3 +
      "[[body]]\nname = \"b\"\nmaterial = \"al\"\nmin = [0.0, 0.0, 0.0]\nsize = [0.0015, 0.0015, 0.001]\n"
      "cells = [6, 6, 4]\n" +
      thermosph::testing::symmetry_wall("[0.0, 0.0, 0.0]", "[1.0, 0.0, 0.0]") +
      thermosph::testing::symmetry_wall("[0.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]"));
  odd_velocity(whole, 0.003);
  odd_velocity(quarter, 0.003);
  for (int i = 0; i < 100; ++i) {
    whole.step();
    quarter.step();
  }
  const double mismatch = worst_mismatch(quarter.state, whole.state, 0.003);
  std::printf("TL quarter: mismatch %.2e of 3 mm after 100 steps, %d images\n", mismatch,
              quarter.state.particles.ghost_count());
  EXPECT_LT(mismatch, 1e-12);
}

TEST(TotalLagrangian, SymmetryPlaneWithConductionMakesTheHalfHeatAsTheWhole) {
  // A conducting block squeezed towards x = 0 (v = -400 m/s sin(pi x / L), plastic heating
  // at the centre, a conductivity raised so that heat moves about two spacings in the run)
  // against its half behind a symmetry plane. The conduction list works in the current
  // configuration: the half's images are the mirrored parents, so its temperatures follow
  // the whole's (CVODE takes the same steps: the norms are means over mirror pairs), and
  // particles pressed towards the plane since t = 0 gain images the reference set lacks
  // (measured: 8.8e-9 K of a 66 K rise; without the appended images 2.3e-2 K).
  const std::string head = R"([scene]
physics = "thermomechanical"
end_time = 1e-5
[thermal]
solver = "cvode_pcg"
relative_tolerance = 1e-10
absolute_tolerance = 1e-10
[mechanics]
formulation = "total_lagrangian"
)" + thermosph::testing::seed_aluminium_material() +
                           "conductivity = 1.0e5\nspecific_heat = 896.0\ntaylor_quinney = 0.9\n";
  thermosph::testing::CoupledSimulation whole(
      head +
      "[[body]]\nname = \"b\"\nmaterial = \"al\"\nmin = [-0.004, -0.001]\nsize = [0.008, 0.002]\ncells = [40, 10]\n");
  thermosph::testing::CoupledSimulation half(
      head +
      "[[body]]\nname = \"b\"\nmaterial = \"al\"\nmin = [0.0, -0.001]\nsize = [0.004, 0.002]\ncells = [20, 10]\n" +
      thermosph::testing::symmetry_wall("[0.0, 0.0]", "[1.0, 0.0]"));
  auto squeeze = [](thermosph::testing::CoupledSimulation& sim) {
    auto& v = sim.state.particles.get<Field::Velocity>();
    const auto& x0 = sim.state.particles.get<Field::ReferencePosition>();
    for (int j = 0; j < sim.state.particles.real_count(); ++j) v[j][0] = -400.0 * std::sin(M_PI * x0[j][0] / 0.008);
    initialise_mechanics(sim.state);
    sim.coupling->start();
  };
  squeeze(whole);
  squeeze(half);
  const int reference_images = half.state.reference.images;
  for (int i = 0; i < 500; ++i) {
    whole.step();
    half.step();
  }
  ASSERT_NEAR(half.state.time, whole.state.time, 1e-15);
  const auto& th = half.state.particles.get<Field::Temperature>();
  const auto& tw = whole.state.particles.get<Field::Temperature>();
  const auto& wph = half.state.particles.get<Field::PlasticWork>();
  double worst = 0.0, rise = 0.0, moved = 0.0;  // moved: the largest departure from adiabatic heating
  for (int j = 0; j < half.state.particles.real_count(); ++j) {
    const int match = matching_row(half.state, whole.state, j, 1e-8);
    ASSERT_GE(match, 0);
    worst = std::max(worst, std::abs(th[j] - tw[match]));
    rise = std::max(rise, th[j] - 293.15);
    moved = std::max(moved, std::abs(th[j] - 293.15 - 0.9 * wph[j] / 896.0));
  }
  const HeatLedger lh = half.coupling->ledger();
  const int appended = half.state.particles.ghost_count() - reference_images;
  std::printf(
      "TL half with conduction: |T half - T whole| %.2e K of a %.2f K rise (conduction moved up to %.2f K), "
      "t = %.2f us, mismatch %.2e of 8 mm, %d reference images + %d appended, %ld intervals\n",
      worst, rise, moved, 1e6 * half.state.time, worst_mismatch(half.state, whole.state, 0.008), reference_images,
      appended, lh.conduction_intervals);
  EXPECT_GT(rise, 1.0);
  EXPECT_GT(moved, 0.1 * rise);  // conduction matters here
  EXPECT_GT(appended, 0);        // the appended images were exercised
  EXPECT_LT(worst, 1e-6 * rise);
  EXPECT_LT(worst_mismatch(half.state, whole.state, 0.008), 1e-12);
  EXPECT_NEAR(lh.thermal, lh.plastic_heat + lh.viscous_heat, 1e-6 * lh.thermal);  // the plane is insulated
}

TEST(TotalLagrangian, ImpactSpeedSweepOnAHeldFaceSurvivesAndTheSwitchCapturesTheShock) {
  // bar_wall_tl with its face held on a symmetry plane (the FE's second wall model) at 50
  // and 1000 m/s, 1200 particles, 10 us: both complete (no instability, every value
  // finite), the balance closed, and the switch turns the viscosity on in the 1000 m/s
  // shock. Measured at 4800 particles: 50 / 200 / 500 / 1000 m/s all complete, drift
  // 0.04-0.16%, viscous share 0.1 / 0.3 / 0.7 / 1.6%; at 1000 m/s the face spreads into a
  // sheet along the plane (the bar 15.4 mm long from 25). (On a repulsive wall the bar
  // breaks through at 1000 m/s in either scheme: the wall's limit, not the scheme's.)
  std::string text = read_file_text(std::string(THERMOSPH_CASES_DIR) + "/bar_wall_tl.toml");
  const std::string repulsive = "kind = \"repulsive\"";
  text.replace(text.find(repulsive), repulsive.size(), "kind = \"symmetry\"");
  double viscous[2] = {0.0, 0.0};
  int i = 0;
  for (const char* speed : {"[-50.0, 0.0]", "[-1000.0, 0.0]"}) {
    Simulation sim(text, {"sph.resolution=0.5", std::string("body.0.velocity=") + speed});
    double worst_drift = 0.0;
    EXPECT_NO_THROW(while (sim.state.time < 1e-5) {
      sim.step();
      worst_drift = std::max(worst_drift, std::abs(energy_report(sim.state).drift));
    }) << speed;
    const auto& x = sim.state.particles.get<Field::Position>();
    for (int j = 0; j < sim.state.particles.real_count(); ++j) ASSERT_TRUE(x[j].allFinite());
    const EnergyReport e = energy_report(sim.state);
    viscous[i++] = e.viscous_fraction;
    std::printf("TL held face at %s m/s: worst drift %.2e, viscous %.4f\n", speed, worst_drift, e.viscous_fraction);
    EXPECT_LT(worst_drift, 1e-2);
  }
  EXPECT_GT(viscous[1], 5.0 * viscous[0]);
}

TEST(TotalLagrangian, HeldFaceIsResolvedAtTheSeedResolution) {
  // cases/bar_wall_tl_held.toml (the face held on a symmetry plane, h = 1.1 spacings) at
  // 1200 and 4800 particles to 35 us: the face width and the length move by less than
  // 0.2% and 0.05% between them (measured 0.02% and 0.002%; at 19 200 and 76 800
  // particles 8.706 / 8.699 mm against 8.710 at 4800, bench/results/tl_held_bar_wall.md).
  // On bar_wall_tl's repulsive wall (h = 1.3), which leaves the face particles a truncated
  // neighbourhood, the two resolutions differ by 0.8% in width (8.462 / 8.530 mm,
  // bench/results/tl_walls.md): this bound would fail there. The peak strain at 4800 sits in the band of the finer runs
  // and the FE's held face (0.311-0.316; FE 0.298).
  const std::string text = read_file_text(std::string(THERMOSPH_CASES_DIR) + "/bar_wall_tl_held.toml");
  BodyShape shape[2];
  double peak[2] = {0.0, 0.0};
  int i = 0;
  for (const char* resolution : {"sph.resolution=0.5", "sph.resolution=1"}) {
    Simulation sim(text, {resolution});
    while (sim.state.time < 35e-6 * (1.0 - 1e-12)) {
      if (sim.state.time + sim.state.dt > 35e-6) sim.state.dt = 35e-6 - sim.state.time;
      sim.step();
    }
    shape[i] = measure_body(sim.state, 0);
    const auto& eps = sim.state.particles.get<Field::EffectivePlasticStrain>();
    peak[i] = *std::max_element(eps.begin(), eps.begin() + sim.state.particles.real_count());
    ++i;
  }
  std::printf(
      "held face, 1200 / 4800 particles: outline width %.4f / %.4f mm, length %.4f / %.4f mm, peak %.4f / %.4f\n",
      1e3 * shape[0].outline_face_width, 1e3 * shape[1].outline_face_width, 1e3 * shape[0].outline_length,
      1e3 * shape[1].outline_length, peak[0], peak[1]);
  EXPECT_NEAR(shape[0].outline_face_width / shape[1].outline_face_width, 1.0, 2e-3);
  EXPECT_NEAR(shape[0].outline_length / shape[1].outline_length, 1.0, 5e-4);
  EXPECT_GT(peak[1], 0.29);
  EXPECT_LT(peak[1], 0.33);
}

namespace {

/// A shipped case run to `end` s (the last step shortened to land on it).
Simulation run_case_to(const std::string& file, const std::vector<std::string>& sets, double end) {
  Simulation sim(read_file_text(std::string(THERMOSPH_CASES_DIR) + "/" + file), sets);
  while (sim.state.time < end * (1.0 - 1e-12)) {
    if (sim.state.time + sim.state.dt > end) sim.state.dt = end - sim.state.time;
    sim.step();
  }
  return sim;
}

int engaged_contacts(const MechanicsState<2>& s) {
  int on = 0;
  for (auto e : s.reference.mirror.engaged) on += e;
  return on;
}

}  // namespace

// The reference lists' stencils (sph/row_stencils.hpp), which the deformation and force
// passes read in place of the lists, hold each row's entries bit for bit: the full list's
// (k, grad W), and the half list's pairs (its upper entries' k and grad W, with dW/dr
// and W of the kernel at |X_j - X_k|, zero where the pair is switched off), at the build
// and after the rigid ghost wall's image pairs are switched off and on again; and the
// lattice rows share them (few distinct stencils).
void expect_stencils_are_the_lists(const MechanicsState<2>& s) {
  const auto& ref = s.reference;
  const int n = s.particles.real_count();
  const auto& x0 = s.particles.get<Field::ReferencePosition>();
  const auto& full = ref.stencils;
  const auto& half = ref.half.stencils;
  with_kernel<2>(s.options.kernel, [&](auto kernel) {
    using K = decltype(kernel);
    for (int j = 0; j < n; ++j) {
      ASSERT_EQ(full.span()[2 * j + 1] - full.span()[2 * j], ref.list.end(j) - ref.list.begin(j)) << j;
      for (int i = full.span()[2 * j], e = ref.list.begin(j); e < ref.list.end(j); ++i, ++e) {
        ASSERT_EQ(j + full.offset()[i], ref.list.neighbours[e]) << j;
        ASSERT_EQ(full.values(0)[i], ref.grad_w[e][0]) << j;
        ASSERT_EQ(full.values(1)[i], ref.grad_w[e][1]) << j;
      }
      ASSERT_EQ(half.span()[2 * j + 1] - half.span()[2 * j], ref.list.end(j) - ref.list.upper[j]) << j;
      for (int i = half.span()[2 * j], e = ref.list.upper[j]; e < ref.list.end(j); ++i, ++e) {
        const int k = ref.list.neighbours[e];
        ASSERT_EQ(j + half.offset()[i], k) << j;
        ASSERT_EQ(half.values(0)[i], ref.grad_w[e][0]) << j;
        ASSERT_EQ(half.values(1)[i], ref.grad_w[e][1]) << j;
        const bool on = !ref.grad_w[e].isZero();
        const double dist = (x0[j] - x0[k]).norm(), hbar = 0.5 * (ref.smoothing_length[j] + ref.smoothing_length[k]);
        ASSERT_EQ(half.values(2)[i], on ? K::dw_dr(dist, hbar) : 0.0) << j;
        ASSERT_EQ(half.values(3)[i], on ? K::w(dist, hbar) : 0.0) << j;
      }
    }
  });
}

TEST(RigidGhostWall, ReferenceStencilsHoldTheListsRowByRowAsTheImagePairsSwitch) {
  Simulation sim(read_file_text(std::string(THERMOSPH_CASES_DIR) + "/bar_wall.toml"), {"output.vtk=false"});
  auto& s = sim.state;
  const int n = s.particles.real_count();
  expect_stencils_are_the_lists(s);
  EXPECT_LT(s.reference.stencils.count(), n / 4);
  EXPECT_LT(s.reference.half.stencils.count(), n / 4);
  auto& mc = s.reference.mirror;
  ASSERT_GT(mc.particle.size(), 10u);
  for (std::size_t c = 0; c < mc.engaged.size(); c += 2) mc.engaged[c] = 0;  // every other contact let go
  apply_mirror_engagement(s);
  int zero_pairs = 0;
  for (int j : mc.rows)
    for (int e = s.reference.list.begin(j); e < s.reference.list.end(j); ++e)
      zero_pairs += s.reference.list.neighbours[e] >= n && s.reference.grad_w[e].isZero();
  EXPECT_GT(zero_pairs, 0);  // the release reached the lists
  expect_stencils_are_the_lists(s);
  std::fill(mc.engaged.begin(), mc.engaged.end(), 1);
  apply_mirror_engagement(s);
  expect_stencils_are_the_lists(s);
}

TEST(RigidGhostWall, HoldsTheFaceExactlyAsTheSymmetryPlaneUntilLiftOff) {
  // bar_wall (the rigid ghost wall) and bar_wall_tl_held differ only in the wall's kind: while the wall
  // pushes, the rigid ghost wall's images are the symmetry plane's, so the two runs are
  // the same bit for bit (1200 particles, 20 us: no release yet; the bar lifts off at
  // about 27 us).
  Simulation ghost = run_case_to("bar_wall.toml", {"sph.resolution=0.5"}, 20e-6);
  Simulation held = run_case_to("bar_wall_tl_held.toml", {"sph.resolution=0.5"}, 20e-6);
  ASSERT_EQ(ghost.state.step, held.state.step);
  EXPECT_EQ(ghost.state.reference.mirror.releases, 0);
  EXPECT_EQ(engaged_contacts(ghost.state), static_cast<int>(ghost.state.reference.mirror.particle.size()));
  EXPECT_GT(ghost.state.reference.mirror.particle.size(), 0u);
  const auto& xg = ghost.state.particles.get<Field::Position>();
  const auto& xh = held.state.particles.get<Field::Position>();
  double worst = 0.0;
  for (int j = 0; j < ghost.state.particles.real_count(); ++j) worst = std::max(worst, (xg[j] - xh[j]).norm());
  EXPECT_EQ(worst, 0.0);
}

TEST(RigidGhostWall, ElasticImpactLastsTwoLengthsOverTheBarSpeedAndTheBarLeaves) {
  // The 10 x 2 mm elastic test bar at 50 m/s, no viscosity: the images hold the face
  // while the wall pushes and let the bar go when their net push turns into a pull as it
  // moves away: at 2L/c (3.738 us) in 1D theory, later in a bar of finite width (its
  // release front disperses). Measured: released at +3.1% (cfl 0.1: +3.0%; h 1.1: +3.3%),
  // at twice the resolution +2.4%; never engaged again; 95.6% (95.1%) of the energy leaves
  // as kinetic; worst drift 6.4e-4 (3.2e-4).
  const double exact = 2.0 * kLength / kBarSpeed;
  double error[2] = {0.0, 0.0};
  int i = 0;
  for (const char* resolution : {"1", "2"}) {
    Simulation sim(tl_bar(-50.0, "[mechanics.artificial_viscosity]\nalpha = 0.0\nbeta = 0.0\n", true, "", "ghost"),
                   {std::string("sph.resolution=") + resolution});
    double worst_drift = 0.0;
    while (sim.state.time < 1.5 * exact) {
      sim.step();
      worst_drift = std::max(worst_drift, std::abs(energy_report(sim.state).drift));
    }
    const auto& mirror = sim.state.reference.mirror;
    const double kinetic_after = energy_report(sim.state).kinetic / sim.state.energy.initial_total;
    error[i++] = mirror.last_release_time / exact - 1.0;
    std::printf(
        "TL rigid ghost wall, resolution %s: released at %.3f us against 2L/c %.3f, %ld releases, "
        "%ld engagements, kinetic after %.3f, drift %.2e\n",
        resolution, 1e6 * mirror.last_release_time, 1e6 * exact, mirror.releases, mirror.engagements, kinetic_after,
        worst_drift);
    EXPECT_GT(mirror.last_release_time, exact) << resolution;
    EXPECT_LT(mirror.last_release_time, 1.04 * exact) << resolution;
    EXPECT_EQ(engaged_contacts(sim.state), 0) << resolution;
    EXPECT_EQ(mirror.engagements, 0) << resolution;
    EXPECT_GT(kinetic_after, 0.9) << resolution;
    EXPECT_LT(worst_drift, 1e-3) << resolution;
  }
  EXPECT_LT(error[1], error[0]);  // nearer 2L/c at the finer resolution
}

TEST(RigidGhostWall, BarWallIsResolvedAtTheSeedResolutionAndLiftsOff) {
  // cases/bar_wall.toml at 1200 and 4800 particles to 35 us: the face held as on
  // the symmetry plane until the bar lifts off (the updated-Lagrangian ghost wall's contact
  // ends at 26.2 us), then free. Against the FE's frictionless contact model
  // (bench/fe_reference, its finest mesh: length 24.418 mm, converged to 0.001 mm; face
  // 8.711 mm): measured 24.414 / 24.415 mm and 8.7150 / 8.7155 mm (widths within 0.01% of
  // each other), the last release at 27.74 / 27.42 us, the peak strain 0.311 at 4800.
  BodyShape shape[2];
  double release[2] = {0.0, 0.0}, peak = 0.0;
  int i = 0;
  for (const char* resolution : {"sph.resolution=0.5", "sph.resolution=1"}) {
    Simulation sim = run_case_to("bar_wall.toml", {resolution}, 35e-6);
    shape[i] = measure_body(sim.state, 0);
    release[i] = sim.state.reference.mirror.last_release_time;
    EXPECT_EQ(engaged_contacts(sim.state), 0) << resolution;
    const auto& eps = sim.state.particles.get<Field::EffectivePlasticStrain>();
    peak = *std::max_element(eps.begin(), eps.begin() + sim.state.particles.real_count());
    EXPECT_LT(std::abs(energy_report(sim.state).drift), 2e-3) << resolution;
    ++i;
  }
  std::printf(
      "rigid ghost wall, 1200 / 4800 particles: outline width %.4f / %.4f mm, length %.4f / %.4f mm, "
      "released at %.2f / %.2f us, peak %.4f at 4800\n",
      1e3 * shape[0].outline_face_width, 1e3 * shape[1].outline_face_width, 1e3 * shape[0].outline_length,
      1e3 * shape[1].outline_length, 1e6 * release[0], 1e6 * release[1], peak);
  EXPECT_NEAR(shape[0].outline_face_width / shape[1].outline_face_width, 1.0, 2e-3);
  for (const BodyShape& s : shape) {
    EXPECT_NEAR(s.outline_length / 24.418e-3, 1.0, 1e-3);
    EXPECT_NEAR(s.outline_face_width / 8.711e-3, 1.0, 5e-3);
  }
  for (double t : release) {
    EXPECT_GT(t, 25e-6);
    EXPECT_LT(t, 29.5e-6);
  }
  EXPECT_GT(peak, 0.29);
  EXPECT_LT(peak, 0.33);
}

TEST(RigidGhostWall, LocalReleaseLetsTheFacePartInPlacesAndStaysStable) {
  // release = "local": each column of the face lets go where its push turns into a pull
  // while it moves away, and engages again where it was let go. In bar_wall the face
  // parts in places in the impact transient (the held face's images pull at 1.3-2.2 us)
  // and comes back, as the FE's contact model lets it; the plastic peak rises towards
  // that model's (FE contact 0.317 / 0.339 / 0.352 on its three meshes, held face 0.264 /
  // 0.285 / 0.293). Measured at 1200 / 4800 particles: 34 / 80 releases, 14 / 40
  // engagements, all released at the end; 24.414 / 24.413 mm, 8.728 / 8.732 mm, peak 0.309
  // / 0.350 (the body-wide release 0.291 / 0.311); drift 7.7e-4 / 3.4e-4.
  double peak[2] = {0.0, 0.0};
  int i = 0;
  for (const char* resolution : {"sph.resolution=0.5", "sph.resolution=1"}) {
    Simulation sim = run_case_to("bar_wall.toml", {resolution, "wall.0.release=\"local\""}, 35e-6);
    const auto& mirror = sim.state.reference.mirror;
    const BodyShape shape = measure_body(sim.state, 0);
    const auto& eps = sim.state.particles.get<Field::EffectivePlasticStrain>();
    peak[i++] = *std::max_element(eps.begin(), eps.begin() + sim.state.particles.real_count());
    std::printf("local release, %s: %ld releases, %ld engagements, length %.4f mm, width %.4f mm, peak %.4f\n",
                resolution, mirror.releases, mirror.engagements, 1e3 * shape.outline_length,
                1e3 * shape.outline_face_width, peak[i - 1]);
    EXPECT_GT(mirror.engagements, 0) << resolution;  // parted in places and came back
    EXPECT_EQ(engaged_contacts(sim.state), 0) << resolution;
    EXPECT_LT(std::abs(energy_report(sim.state).drift), 2e-3) << resolution;
    EXPECT_NEAR(shape.outline_length / 24.418e-3, 1.0, 1e-3) << resolution;
    EXPECT_NEAR(shape.outline_face_width / 8.711e-3, 1.0, 5e-3) << resolution;
  }
  EXPECT_GT(peak[1], 0.33);  // the contact model's band, above the held face's 0.31
  EXPECT_LT(peak[1], 0.37);
}

TEST(RigidGhostWall, RefusesWhatItCannotModel) {
  // A body near the wall but not on it: its images would read the gap as material.
  const std::string bar = tl_bar(-50.0, "", true, "", "ghost");
  const std::string gap = [&] {
    std::string text = bar;
    const std::string on = "min = [0.0, -0.001]";
    text.replace(text.find(on), on.size(), "min = [0.0001, -0.001]");
    return text;
  }();
  try {
    Simulation sim(gap);
    FAIL() << "a body a gap away from a rigid ghost wall was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("must touch it"), std::string::npos) << e.what();
  }
}

TEST(RigidGhostWall, StopsNamingTheFirstParticleThroughIt) {
  // A particle beyond the plane went through the wall within one step: the run stops
  // with its id, the step and the time. The search takes the nearest distance first in a
  // many-lane loop and the exact per-row test only within a nanometre of the plane: a
  // crossing of 1e-15 m alone stops it, and of two crossings the first row in index
  // order is named (not the deeper one).
  struct Crossing {
    double depth_first, depth_second;  ///< how far rows n/3 and 2n/3 are through (0: not)
  };
  for (const Crossing c : {Crossing{1e-15, 0.0}, Crossing{1e-4, 0.5}}) {
    Simulation sim(tl_bar(-50.0, "", true, "", "ghost"));
    sim.step();
    ASSERT_NO_THROW(update_mirror_contacts(sim.state));  // nothing crossed yet
    auto& x = sim.state.particles.get<Field::Position>();
    const auto& id = sim.state.particles.get<Field::ParticleId>();
    const int n = sim.state.particles.real_count();
    const int first = n / 3, second = 2 * n / 3;
    x[first][0] = -c.depth_first;
    if (c.depth_second > 0.0) x[second][0] = -c.depth_second;
    try {
      update_mirror_contacts(sim.state);
      FAIL() << "a particle " << c.depth_first << " m through the rigid ghost wall was not reported";
    } catch (const InstabilityError& e) {
      EXPECT_EQ(e.particle_id, id[first]) << e.what();
      EXPECT_EQ(e.step, sim.state.step);
      EXPECT_NE(std::string(e.what()).find("went through rigid ghost wall"), std::string::npos) << e.what();
    }
  }
}

TEST(RigidGhostWall, HoldsWhatHasNoImagesOffTheWallAsAKinematicWall) {
  // A body beyond the images' reach at t = 0 runs into the wall at 1000 m/s: the backstop
  // holds each of its particles at half a spacing, as a kinematic wall would (the capture
  // takes their normal velocity; its work goes to the wall's), and the bar's contacts stay
  // the images'. Before the backstop the run stopped when the block's first particle
  // crossed the plane. Measured: nearest 1.000000000 half spacings, the capture -270 J/m
  // of the 1417 J/m of kinetic energy.
  const std::string bar = tl_bar(-50.0, "", true, "", "ghost");
  const std::string block =
      "[[body]]\nname = \"block\"\nmaterial = \"al\"\nmin = [0.003, 0.002]\nsize = [0.001, 0.001]\n"
      "cells = [5, 5]\nvelocity = [-1000.0, 0.0]\n";
  Simulation sim(bar + block);
  const auto& x = sim.state.particles.get<Field::Position>();
  const auto& body = sim.state.particles.get<Field::BodyId>();
  const double half_spacing = 0.5 * sim.state.bodies[1].spacing[0];
  const double kinetic0 = energy_report(sim.state).kinetic;
  double nearest = 1.0;
  ASSERT_NO_THROW(while (sim.state.time < 1e-5) {
    sim.step();
    for (int j = 0; j < sim.state.particles.real_count(); ++j)
      if (body[j] == 1) nearest = std::min(nearest, x[j][0]);
  });
  std::printf("block on the rigid ghost wall's backstop: nearest %.9f of half a spacing, wall work %.4g J/m of %.4g\n",
              nearest / half_spacing, sim.state.energy.wall_work, kinetic0);
  EXPECT_GE(nearest, half_spacing * (1.0 - 1e-9));
  EXPECT_LT(nearest, half_spacing * 1.01);     // it did arrive: the block's face is held there
  EXPECT_LT(sim.state.energy.wall_work, 0.0);  // the capture is inelastic
  EXPECT_LT(std::abs(energy_report(sim.state).drift), 2e-2);
}

TEST(RigidGhostWall, ShippedBarWallAt1000MetresPerSecondCompletesWithTheShockCaptured) {
  // cases/bar_wall.toml at 1000 m/s (20x the seed's), 1200 particles, 10 us: the rim folds
  // onto the wall beyond the images' reach (before the backstop: stopped at 6.1 us, at 4800
  // particles, a rim particle through the plane). It completes, every value finite, no
  // particle across the plane, and the viscosity switch (no floor) opens in the shock:
  // its peak against the seed's 50 m/s (measured 0.201 against 0.010; nearest to the
  // plane 0.023 / 0.39 spacings, an image-held face particle; drift 2.8e-3 / 7.7e-4; the
  // backstop's capture 34 J/m of 2.5e5 at 1000 m/s).
  double alpha_peak[2] = {0.0, 0.0};
  int i = 0;
  for (const char* speed : {"body.0.velocity=[-50.0, 0.0]", "body.0.velocity=[-1000.0, 0.0]"}) {
    Simulation sim(read_file_text(std::string(THERMOSPH_CASES_DIR) + "/bar_wall.toml"), {"sph.resolution=0.5", speed});
    const auto& x = sim.state.particles.get<Field::Position>();
    const auto& alpha = sim.state.particles.get<Field::ViscosityAlpha>();
    const int n = sim.state.particles.real_count();
    double nearest = 1.0, worst_drift = 0.0;
    ASSERT_NO_THROW(while (sim.state.time < 10e-6) {
      sim.step();
      for (int j = 0; j < n; ++j) {
        nearest = std::min(nearest, x[j][0]);
        alpha_peak[i] = std::max(alpha_peak[i], alpha[j]);
      }
      worst_drift = std::max(worst_drift, std::abs(energy_report(sim.state).drift));
    }) << speed;
    for (int j = 0; j < n; ++j) ASSERT_TRUE(x[j].allFinite()) << speed;
    std::printf("bar_wall, %s: nearest %.4g dp, drift %.2e, alpha peak %.3f, wall work %.4g J/m\n", speed,
                nearest / sim.state.bodies[0].spacing[0], worst_drift, alpha_peak[i], sim.state.energy.wall_work);
    EXPECT_GT(nearest, 0.0) << speed;
    EXPECT_LT(worst_drift, 1e-2) << speed;
    ++i;
  }
  EXPECT_GT(alpha_peak[1], 10.0 * alpha_peak[0]);
}

TEST(RigidGhostWall, CoupledBarLiftsOffWithTheWallInsulatedAndItsLedgerClosed) {
  // cases/bar_wall_thermal.toml (the rigid ghost wall, conduction on) at 1200 particles
  // to 35 us, past the lift-off: the images carry their parents' temperatures, so the
  // wall is insulated whether it holds the face or not and conduction conserves the heat;
  // the ledger kinetic + elastic + thermal + cold work closes. Measured: released at
  // 27.78 us, thermal 563.6322 = plastic 563.1491 + viscous 0.4831 J/m, the ledger 635.0
  // of 632.8 J/m (+0.35%: the hypoelastic stress rate is not an elastic potential, as in
  // the repulsive-wall test above).
  thermosph::testing::CoupledSimulation sim(read_file_text(std::string(THERMOSPH_CASES_DIR) + "/bar_wall_thermal.toml"),
                                            {"sph.resolution=0.5"});
  ASSERT_TRUE(sim.coupling->conducting());
  sim.run_until(35e-6);
  const auto [kinetic, elastic, balance, initial, l] = ledger_of(sim);
  std::printf(
      "TL ghost wall, coupled: released at %.2f us, thermal %.4f = plastic %.4f + viscous %.4f, "
      "ledger %.3f of %.3f\n",
      1e6 * sim.state.reference.mirror.last_release_time, l.thermal, l.plastic_heat, l.viscous_heat, balance, initial);
  EXPECT_EQ(engaged_contacts(sim.state), 0);
  EXPECT_GT(sim.state.reference.mirror.last_release_time, 25e-6);
  EXPECT_NEAR(l.thermal, l.plastic_heat + l.viscous_heat, 1e-6 * l.thermal);
  EXPECT_NEAR(balance, initial, 0.01 * initial);
  EXPECT_GT(l.thermal, 0.5 * initial);
}
