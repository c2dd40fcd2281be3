// Stability stress tests (issue 8): each run is bounded in time and must either survive
// with bounded error or stop cleanly with InstabilityError (the program's exit 3) -- never
// hang, never carry a non-finite value on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include "io/atomic_file.hpp"
#include "mechanics/passes.hpp"
#include "sph/errors.hpp"
#include "test_support.hpp"

using namespace thermosph;
using thermosph::testing::Simulation;

namespace {

constexpr double kSpacing = 2e-4;         // the test bar: 10 mm x 2 mm, 50 x 10 particles
constexpr double kBarSpeed = 5351.0;      // sqrt(E / (rho (1 - nu^2))), plane strain, m/s
constexpr double kMaxEnergyDrift = 0.05;  // the program's default mechanics.max_energy_drift

struct Outcome {
  bool stable = true;       ///< reached the end time with a closed energy balance
  bool clean_stop = false;  ///< InstabilityError thrown (the program exits 3)
  double worst_drift = 0.0;
  double min_pair = 1e300;           ///< smallest distance between two real particles seen, m
  double min_wall_distance = 1e300;  ///< smallest x of a real particle (wall at x = 0), m
  double alpha_peak = 0.0;           ///< largest switch alpha seen (0 without the switch)
  double time = 0.0;
};

double min_pair_distance(const MechanicsState<2>& s) {
  const auto& x = s.particles.get<Field::Position>();
  double best = 1e300;
  for (int j = 0; j < s.particles.real_count(); ++j)
    for (int e = s.neighbours.begin(j); e < s.neighbours.end(j); ++e) {
      const int k = s.neighbours.neighbours[e];
      if (k < s.particles.real_count()) best = std::min(best, (x[j] - x[k]).norm());
    }
  return best;
}

/// Step to `until`; the energy-drift limit of the runner is applied here too.
Outcome run(Simulation& sim, double until, int sample_every = 10) {
  Outcome o;
  try {
    while (sim.state.time < until) {
      sim.step();
      if (sim.state.step % sample_every) continue;
      const EnergyReport e = energy_report(sim.state);
      o.worst_drift = std::max(o.worst_drift, std::abs(e.drift));
      if (!(o.worst_drift <= kMaxEnergyDrift)) {
        o.stable = false;
        o.clean_stop = true;  // the runner throws InstabilityError here
        break;
      }
      o.min_pair = std::min(o.min_pair, min_pair_distance(sim.state));
      const auto& x = sim.state.particles.get<Field::Position>();
      for (int j = 0; j < sim.state.particles.real_count(); ++j)
        o.min_wall_distance = std::min(o.min_wall_distance, x[j][0]);
      if (sim.state.particles.has(Field::ViscosityAlpha)) {
        const auto& a = sim.state.particles.get<Field::ViscosityAlpha>();
        o.alpha_peak =
            std::max(o.alpha_peak, *std::max_element(a.begin(), a.begin() + sim.state.particles.real_count()));
      }
    }
  } catch (const InstabilityError&) {
    o.stable = false;
    o.clean_stop = true;
  }
  o.time = sim.state.time;
  return o;
}

bool all_finite(const MechanicsState<2>& s) {
  const auto& x = s.particles.get<Field::Position>();
  const auto& v = s.particles.get<Field::Velocity>();
  const auto& S = s.particles.get<Field::DeviatoricStress>();
  for (int j = 0; j < s.particles.real_count(); ++j)
    if (!x[j].allFinite() || !v[j].allFinite() || !S[j].allFinite()) return false;
  return true;
}

}  // namespace

TEST(Stability, CflSweepFindsTheLimitAndTheDefaultSitsBelowIt) {
  // The elastic bar through its wall contact (2L/c = 3.7 us) at CFL 0.1 ... 1.5, with the
  // default scheme (constant alpha = beta = 1; the artificial stress on closer pairs).
  // Measured: worst drifts 0.10 / 0.26 / 0.41 / 0.40 / 0.89% through 1.2, and at 1.5 the run
  // stops cleanly (exit 3) with the balance at 23%: "accurate" (within 1%) holds through 1.2.
  // (The viscosity switch, floor 0.2, survived every CFL with 0.02 / 0.09 / 0.29 / 0.68 /
  // 1.3 / 3.0%: through 0.9 within 1%.)
  double largest_accurate = 0.0;
  // The parser caps cfl at 1; the sweep sets the option directly.
  for (double cfl : {0.1, 0.3, 0.6, 0.9, 1.2, 1.5}) {
    Simulation sim(thermosph::testing::elastic_bar_on_wall(-50.0));
    sim.state.options.cfl = cfl;
    initialise_mechanics(sim.state);
    const Outcome o = run(sim, 4.5e-6);
    if (cfl <= 0.9) {
      EXPECT_TRUE(o.stable) << cfl;
      EXPECT_LT(o.worst_drift, 0.01) << cfl;
    } else {
      EXPECT_TRUE(o.stable || o.clean_stop) << cfl;  // survives, or stops with the report
    }
    if (o.stable) {
      EXPECT_TRUE(all_finite(sim.state)) << cfl;
      if (o.worst_drift < 0.01) largest_accurate = std::max(largest_accurate, cfl);
    }
    std::printf("cfl %.2f: %s at t = %.3g s, worst drift %.3g\n", cfl, o.stable ? "stable" : "stopped", o.time,
                o.worst_drift);
  }
  EXPECT_GE(largest_accurate, 0.6);  // the default 0.3 has at least a factor 2 of margin
  EXPECT_GT(largest_accurate, MechanicsOptions{}.cfl);
}

TEST(Stability, ImpactSpeedSweepKeepsTheWallAndCapturesTheShock) {
  // The seed's elastic-plastic aluminium (bar_wall) on the ghost wall at 50 ... 1000 m/s,
  // with the switch: no particle crosses the wall plane, nothing non-finite, and the
  // switch's alpha grows with the shock strength.
  std::vector<double> peaks;
  for (double speed : {50.0, 200.0, 500.0, 1000.0}) {
    const std::string scene = thermosph::testing::bar_on_wall(
        -speed, thermosph::testing::seed_aluminium_material(),
        "[mechanics.artificial_viscosity]\nswitch = \"morris_monaghan\"\nalpha_min = 0.1\n");
    Simulation sim(scene);
    const Outcome o = run(sim, 3e-6, 5);
    EXPECT_TRUE(o.stable) << speed << " m/s stopped at t = " << o.time;
    EXPECT_TRUE(all_finite(sim.state)) << speed;
    EXPECT_GT(o.min_wall_distance, 0.0) << speed << " m/s: a particle crossed the wall";
    peaks.push_back(o.alpha_peak);
    std::printf("%.0f m/s: alpha peak %.3f, closest to the wall %.3g dp, min pair %.3g dp, drift %.3g\n", speed,
                o.alpha_peak, o.min_wall_distance / kSpacing, o.min_pair / kSpacing, o.worst_drift);
  }
  // Measured alpha peaks 0.109 / 0.135 / 0.184 / 0.259 (floor 0.1): the steady state of the
  // switch, alpha = S / (S + decay c/h) with S ~ dv / 2h across the smeared front, grows
  // with the jump; the closest approach to the wall 0.44 / 0.35 / 0.18 / 0.12 dp.
  for (std::size_t i = 1; i < peaks.size(); ++i) EXPECT_GT(peaks[i], peaks[i - 1]);
  EXPECT_GT(peaks.back() - 0.1, 10.0 * (peaks.front() - 0.1));  // the source above the floor, 1000 vs 50 m/s
}

TEST(Stability, JitteredLatticeSurvivesTheImpact) {
  // 10% / 20% / 30% of the spacing of uniform random jitter on the elastic bar's lattice:
  // the impact still closes its energy balance and the bar rebounds.
  for (double jitter : {0.1, 0.2, 0.3}) {
    Simulation sim(thermosph::testing::elastic_bar_on_wall(-50.0));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-jitter * kSpacing, jitter * kSpacing);
    auto& x = sim.state.particles.get<Field::Position>();
    for (int j = 0; j < sim.state.particles.real_count(); ++j) {
      x[j][0] = std::max(x[j][0] + u(rng), 0.05 * kSpacing);  // stay on the material side of the wall
      x[j][1] += u(rng);
    }
    initialise_mechanics(sim.state);
    const Outcome o = run(sim, 4.5e-6);
    // Measured worst drifts 0.29% / 0.34% / 1.5% with the default scheme (the constant
    // viscosity, the artificial stress on closer pairs; the viscosity switch with a floor of
    // 0.2: 0.08% / 0.12% / 1.0%; Monaghan's artificial stress: 0.40% / 0.57% / 3.4%): within 1%
    // up to 20% jitter is asserted; at 30% the closest pairs start at 0.4 dp, and surviving
    // (the balance inside the program's 5% limit, which `stable` already means) is.
    EXPECT_TRUE(o.stable) << jitter;
    if (jitter < 0.25) {
      EXPECT_LT(o.worst_drift, 0.01) << jitter;
    }
    const auto& v = sim.state.particles.get<Field::Velocity>();
    double vx = 0.0;
    for (int j = 0; j < sim.state.particles.real_count(); ++j) vx += v[j][0];
    EXPECT_GT(vx / sim.state.particles.real_count(), 20.0) << jitter;  // rebounding (50 m/s in, elastic)
    std::printf("jitter %.1f: drift %.3g, min pair %.3g dp, mean rebound %.1f m/s\n", jitter, o.worst_drift,
                o.min_pair / kSpacing, vx / sim.state.particles.real_count());
  }
}

namespace {

struct Ringing {
  bool survived = true;  ///< no InstabilityError and the balance inside the program's 5% limit
  double period = 0.0, worst_drift = 0.0, kinetic_kept = 0.0, time = 0.0;
  double closed_until = -1.0;  ///< last time the balance was still within 1% (-1: throughout)
};

// Free-free bar, first axial mode v_x = V cos(pi x / L) (V = 5 m/s, strain 1e-3):
// period 2L/c_bar. Returns the period from the zero crossings of the left end's
// velocity, the worst energy drift, and the kinetic energy peak of the last period
// over the initial energy.
Ringing ring(const std::string& extra, double periods) {
  Simulation sim(thermosph::testing::elastic_bar_on_wall(0.0, extra, /*wall=*/false));
  const double length = 0.010, amplitude = 5.0, period = 2.0 * length / kBarSpeed;
  auto& v = sim.state.particles.get<Field::Velocity>();
  const auto& x = sim.state.particles.get<Field::Position>();
  for (int j = 0; j < sim.state.particles.real_count(); ++j) v[j][0] = amplitude * std::cos(M_PI * x[j][0] / length);
  initialise_mechanics(sim.state);
  const double e0 = sim.state.energy.initial_total;
  int left = 0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j)
    if (x[j][0] < x[left][0] || (x[j][0] == x[left][0] && std::abs(x[j][1]) < std::abs(x[left][1]))) left = j;
  const int left_id = sim.state.particles.get<Field::ParticleId>()[left];
  std::vector<double> crossings;
  double last = amplitude;
  Ringing r;
  try {
    while (sim.state.time < periods * period) {
      sim.step();
      const double now = sim.state.particles.get<Field::Velocity>()[sim.row_of(left_id)][0];
      if ((now > 0.0) != (last > 0.0)) crossings.push_back(sim.state.time);
      last = now;
      if (sim.state.step % 20 == 0) {
        const EnergyReport e = energy_report(sim.state);
        r.worst_drift = std::max(r.worst_drift, std::abs(e.drift));
        if (r.worst_drift > 0.01 && r.closed_until < 0.0) r.closed_until = sim.state.time;
        if (r.worst_drift > kMaxEnergyDrift) {  // the runner stops here (exit 3)
          r.survived = false;
          break;
        }
        if (sim.state.time > (periods - 1.0) * period) r.kinetic_kept = std::max(r.kinetic_kept, e.kinetic / e0);
      }
    }
  } catch (const InstabilityError&) {
    r.survived = false;
  }
  r.time = sim.state.time;
  if (crossings.size() >= 3) r.period = 2.0 * (crossings.back() - crossings.front()) / (crossings.size() - 1);
  return r;
}

double period_error(const Ringing& r, double period) { return std::abs(r.period / period - 1.0); }

}  // namespace

TEST(Stability, FreeBarRingsFiftyPeriods) {
  const double period = 2.0 * 0.010 / kBarSpeed;  // 3.74 us
  // The viscosity switch (floor 0.2; artificial stress 0.3 on closer pairs): the mode
  // rings on and the balance stays closed. Measured: period 1.0405 T, balance within 1%
  // throughout (worst 0.007%), 32% of the mode's energy left in the last period (56% with
  // a floor of 0.1; the constant viscosity below keeps 0.4%).
  const Ringing switched = ring("[mechanics.artificial_viscosity]\nswitch = \"morris_monaghan\"\n", 50.0);
  EXPECT_TRUE(switched.survived);
  EXPECT_LT(switched.closed_until, 0.0);  // never past 1%
  EXPECT_GT(switched.kinetic_kept, 0.25);
  EXPECT_NEAR(switched.period / period, 1.0, 0.06);
  // The seed's form (constant alpha = beta = 1, Monaghan's artificial stress at the spacing):
  // survives inside the 5% limit, but the viscosity takes almost all of the mode.
  // (Measured before: the switch with no floor and no artificial stress opened the balance
  // past 1% at 17 periods and past 5% at 47; with Monaghan's artificial stress and no floor
  // it pumped energy in until the 5% limit stopped it at 7 periods: the parser refuses it.)
  const Ringing seed = ring(
      "[mechanics.artificial_viscosity]\nswitch = \"constant\"\n[mechanics.artificial_stress]\nonset = \"spacing\"\n",
      50.0);
  EXPECT_TRUE(seed.survived);
  EXPECT_LT(seed.kinetic_kept, 0.05);
  // The default (the constant viscosity, the artificial stress on closer pairs only): the
  // viscosity takes the mode as in the seed's form, and the balance stays closed. Measured:
  // 0.39% of the mode left, worst drift 0.027% (the seed's form 3.6%: Monaghan's onset).
  const Ringing defaults = ring("", 50.0);
  EXPECT_TRUE(defaults.survived);
  EXPECT_LT(defaults.closed_until, 0.0);  // never past 1%
  EXPECT_LT(defaults.kinetic_kept, 0.05);
  std::printf(
      "switch: period %.4f T, worst drift %.3g, kinetic kept %.4f; seed form: period %.4f T, worst drift "
      "%.3g, kinetic kept %.4f; default: worst drift %.3g, kinetic kept %.4f\n",
      switched.period / period, switched.worst_drift, switched.kinetic_kept, seed.period / period, seed.worst_drift,
      seed.kinetic_kept, defaults.worst_drift, defaults.kinetic_kept);
}

TEST(Stability, FreeBarPeriodErrorFallsWithResolutionAndOnlyMonaghansArtificialStressAddsToIt) {
  // 5 periods, constant viscosity. Without the artificial stress the period error is the
  // plain-SPH free-surface deficiency (10 particles across; the pulse test reads 3.5% slow
  // for the lateral surfaces alone): measured 4.1% at 10 across, 1.65% at 20. Monaghan's
  // artificial stress (eps 0.3, acting at the spacing) weakens the pair forces in tension
  // and lengthens the period further (measured 7.9% at 10 across), with a 1.5% energy
  // drift against 0.03%. On closer pairs only (the default onset) it leaves the ringing
  // bar's period and balance as they are without it (measured 4.11% and 0.03% again).
  const double period = 2.0 * 0.010 / kBarSpeed;
  const std::string constant = "[mechanics.artificial_viscosity]\nswitch = \"constant\"\n";
  const std::string no_stress = "[mechanics.artificial_stress]\nepsilon = 0.0\n";
  const Ringing coarse = ring(constant + no_stress, 5.0),
                fine = ring(constant + no_stress + "[sph]\nresolution = 2\n", 5.0);
  const Ringing monaghan = ring(constant + "[mechanics.artificial_stress]\nonset = \"spacing\"\n", 5.0);
  const Ringing closer = ring(constant + "[mechanics.artificial_stress]\nonset = \"closer\"\n", 5.0);
  const double e_coarse = period_error(coarse, period), e_fine = period_error(fine, period);
  std::printf(
      "period error: %.4f at 10 across, %.4f at 20 across; %.4f with Monaghan's artificial stress, %.4f on closer "
      "pairs; drifts %.3g / %.3g / %.3g\n",
      e_coarse, e_fine, period_error(monaghan, period), period_error(closer, period), coarse.worst_drift,
      monaghan.worst_drift, closer.worst_drift);
  EXPECT_LT(e_fine, 0.6 * e_coarse);
  EXPECT_LT(e_fine, 0.025);
  EXPECT_GT(period_error(monaghan, period), e_coarse + 0.02);
  EXPECT_GT(monaghan.worst_drift, 10.0 * coarse.worst_drift);
  EXPECT_NEAR(period_error(closer, period), e_coarse, 0.002);
  EXPECT_LT(closer.worst_drift, 2.0 * coarse.worst_drift);
}

TEST(Stability, PlateInTensionKeepsItsParticlesApartWithTheArtificialStress) {
  // A free 10 mm x 2 mm plate given v_x = V (2x/L - 1), V = 300 m/s: it stretches (strain
  // rate 6e4 /s, peak strain about 6%, elastic: a tension of GPa) and rings, 10 us. The
  // tensile instability pulls plain-SPH particles together; the artificial stress holds
  // them apart. Measured closest pair (of dp) and worst drift:
  //   constant viscosity (the default): none 0.876 (0.09%), Monaghan's 0.954 (1.0%), closer pairs
  //   (the default) 0.916 (0.08%)
  //   the switch (floor 0.2): none 0.462 (1.3%), closer pairs 0.796 (0.11%)
  //   (floor 0.1: 0.213 and 0.767).
  // With little viscosity left the instability is much stronger, and the artificial
  // stress is what keeps the pairs apart; on closer pairs it costs no energy error.
  auto stretched = [](const std::string& extra) {
    constexpr double kPull = 300.0, kPullTime = 10e-6;
    Simulation sim(thermosph::testing::elastic_bar_on_wall(0.0, extra, /*wall=*/false));
    auto& v = sim.state.particles.get<Field::Velocity>();
    const auto& x = sim.state.particles.get<Field::Position>();
    for (int j = 0; j < sim.state.particles.real_count(); ++j) v[j][0] = kPull * (2.0 * x[j][0] / 0.010 - 1.0);
    initialise_mechanics(sim.state);
    return run(sim, kPullTime, 5);
  };
  const std::string constant = "[mechanics.artificial_viscosity]\nswitch = \"constant\"\n";
  const std::string none = "[mechanics.artificial_stress]\nepsilon = 0.0\n";
  const std::string switched = "[mechanics.artificial_viscosity]\nswitch = \"morris_monaghan\"\n";
  const Outcome c_none = stretched(constant + none),
                c_monaghan = stretched(constant + "[mechanics.artificial_stress]\nonset = \"spacing\"\n"),
                c_closer = stretched(constant), d_none = stretched(switched + none), d_closer = stretched(switched);
  std::printf(
      "plate in tension, closest pair / dp (drift): constant: none %.3f (%.3g), Monaghan %.3f (%.3g), closer "
      "%.3f (%.3g); switch: none %.3f (%.3g), closer %.3f (%.3g)\n",
      c_none.min_pair / kSpacing, c_none.worst_drift, c_monaghan.min_pair / kSpacing, c_monaghan.worst_drift,
      c_closer.min_pair / kSpacing, c_closer.worst_drift, d_none.min_pair / kSpacing, d_none.worst_drift,
      d_closer.min_pair / kSpacing, d_closer.worst_drift);
  for (const Outcome* o : {&c_none, &c_monaghan, &c_closer, &d_none, &d_closer}) EXPECT_TRUE(o->stable);
  EXPECT_GT(c_monaghan.min_pair, 0.9 * kSpacing);
  EXPECT_GT(c_monaghan.min_pair, c_none.min_pair + 0.04 * kSpacing);
  EXPECT_GT(c_closer.min_pair, c_none.min_pair + 0.02 * kSpacing);
  EXPECT_LT(c_closer.worst_drift, 0.2 * c_monaghan.worst_drift);
  EXPECT_GT(d_closer.min_pair, 0.75 * kSpacing);
  EXPECT_GT(d_closer.min_pair, d_none.min_pair + 0.25 * kSpacing);
  EXPECT_LT(d_closer.worst_drift, 0.005);
}

namespace {

/// Connected pieces of the particle set: particles closer than 1.5 spacings are joined.
int pieces(const MechanicsState<2>& s, double spacing) {
  const int n = s.particles.real_count();
  const auto& x = s.particles.get<Field::Position>();
  std::vector<int> parent(n);
  for (int j = 0; j < n; ++j) parent[j] = j;
  auto root = [&](int j) {
    while (parent[j] != j) j = parent[j] = parent[parent[j]];
    return j;
  };
  for (int j = 0; j < n; ++j)
    for (int e = s.neighbours.begin(j); e < s.neighbours.end(j); ++e) {
      const int k = s.neighbours.neighbours[e];
      if (k < n && (x[j] - x[k]).norm() < 1.5 * spacing) parent[root(j)] = root(k);
    }
  int count = 0;
  for (int j = 0; j < n; ++j) count += root(j) == j;
  return count;
}

std::string read_case(const std::string& name) {
  std::ifstream in(std::string(THERMOSPH_CASES_DIR) + "/" + name);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

TEST(Stability, RubberRingsBounceWholeWithTheArtificialStressAndTearWithout) {
  // cases/rubber_rings.toml (Gray, Monaghan & Swift 2001) at 3/4 resolution (7.5
  // particles across a ring), to 14 ms (contact ends near 12 ms); without the artificial
  // stress to 6 ms. Measured at full
  // resolution: with the artificial stress 2 pieces, rebound 5.56 m/s of 7.88, closest
  // pair 0.56 dp; without it 16 pieces and pairs at 0.02 dp (the tensile instability
  // tears the stretched far sides); the switch (floor 0.1) without it: 27 pieces.
  const std::string scene = read_case("rubber_rings.toml");
  ASSERT_FALSE(scene.empty());
  const double spacing = 0.001 / 0.75;
  auto run_rings = [&](const std::string& epsilon, double until) {
    Simulation sim(scene, {"sph.resolution=0.75", "mechanics.artificial_stress.epsilon=" + epsilon});
    const Outcome o = run(sim, until, 20);
    const auto& v = sim.state.particles.get<Field::Velocity>();
    const auto& body = sim.state.particles.get<Field::BodyId>();
    double vx[2] = {0.0, 0.0};
    int count[2] = {0, 0};
    for (int j = 0; j < sim.state.particles.real_count(); ++j) {
      vx[body[j]] += v[j][0];
      ++count[body[j]];
    }
    struct {
      Outcome o;
      int pieces;
      double left, right;
    } r{o, pieces(sim.state, spacing), vx[0] / count[0], vx[1] / count[1]};
    std::printf("rings, artificial stress %s: %d pieces, rebound %.2f / %.2f m/s, closest pair %.3f dp, drift %.3g\n",
                epsilon.c_str(), r.pieces, r.left, r.right, o.min_pair / spacing, o.worst_drift);
    return r;
  };
  const auto with = run_rings("0.3", 14e-3);
  EXPECT_TRUE(with.o.stable);
  EXPECT_EQ(with.pieces, 2);
  EXPECT_LT(with.left, -3.0);  // moving apart
  EXPECT_GT(with.right, 3.0);
  EXPECT_GT(with.o.min_pair, 0.4 * spacing);
  const auto without = run_rings("0.0", 6e-3);  // torn by then (10 pieces at 4 ms at full resolution)
  EXPECT_GT(without.pieces, 2);
  EXPECT_LT(without.o.min_pair, 0.2 * spacing);
}

namespace {

// The shipped bar_wall (total Lagrangian) after 20 steps, its plan fused as the program
// runs it.
Simulation bar_wall_after_20_steps() {
  Simulation sim(read_file_text(std::string(THERMOSPH_CASES_DIR) + "/bar_wall.toml"));
  sim.plan = fuse_row_steps(std::move(sim.plan));
  for (int i = 0; i < 20; ++i) sim.step();
  return sim;
}

}  // namespace

// The health check (mechanics/passes.hpp) in its two scans: the first bad row in index
// order is named, with the reason; a NaN stress stops the run in the step it appears.
TEST(Stability, TheHealthCheckNamesTheFirstBadParticleAndTheStepItWentBadIn) {
  {
    Simulation sim = bar_wall_after_20_steps();
    auto& p = sim.state.particles;
    const auto& id = p.get<Field::ParticleId>();
    EXPECT_NO_THROW(check_health(sim.state));
    // check_health must stop, naming the particle of row `row` and `reason`.
    const auto expect_stop = [&](int row, const char* reason) {
      try {
        check_health(sim.state);
        ADD_FAILURE() << "no throw (expected: " << reason << ")";
      } catch (const InstabilityError& e) {
        EXPECT_EQ(e.particle_id, id[row]) << reason;
        EXPECT_NE(std::string(e.what()).find(reason), std::string::npos) << e.what();
      }
    };
    p.get<Field::Velocity>()[10][1] = std::numeric_limits<double>::quiet_NaN();
    p.get<Field::DeviatoricStress>()[50](2, 2) = std::numeric_limits<double>::infinity();
    expect_stop(50, "non-finite density or stress");  // the material state is scanned first
    p.get<Field::DeviatoricStress>()[50](2, 2) = 0.0;
    expect_stop(10, "non-finite position or velocity");
    p.get<Field::Velocity>()[10][1] = 0.0;
    p.get<Field::Density>()[7] *= 100.0;
    p.get<Field::Density>()[9] /= 100.0;
    expect_stop(7, "density collapse: rho/rho0 = ");
  }
  {
    // Through the plan: a NaN in row 50's stress before step 21 is in the state after the
    // stress update; the step stops there (step 21, before its forces spread it to the
    // neighbours), naming that particle.
    Simulation sim = bar_wall_after_20_steps();
    auto& p = sim.state.particles;
    const int id_50 = p.get<Field::ParticleId>()[50];
    p.get<Field::DeviatoricStress>()[50](0, 1) = p.get<Field::DeviatoricStress>()[50](1, 0) =
        std::numeric_limits<double>::quiet_NaN();
    const Vec<2> a_before = p.get<Field::Acceleration>()[49];
    try {
      sim.step();
      FAIL() << "no throw";
    } catch (const InstabilityError& e) {
      EXPECT_EQ(e.step, 21);
      EXPECT_EQ(e.particle_id, id_50);
      EXPECT_NE(std::string(e.what()).find("unstable at step 21"), std::string::npos) << e.what();
    }
    EXPECT_EQ(p.get<Field::Acceleration>()[49], a_before);  // no force pass ran on the NaN
  }
}
