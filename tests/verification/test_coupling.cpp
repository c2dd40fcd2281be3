// Thermo-mechanical coupling: adiabatic heating exact per particle, the energy
// ledger of a coupled impact closed by an independent elastic energy, thermal
// expansion of a free and a confined block against thermo-elasticity, the Lie
// splitting error's first order in the coupling interval, convective cooling at
// h A (T - T_inf), and a mechanics scene that builds no thermal object.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "test_support.hpp"
#include "thermal/solver/cvode_heat_integrator.hpp"

using namespace thermosph;
using namespace thermosph::testing;

namespace {

// A thermomechanical scene of one elastic aluminium block (testing::elastic_material:
// yield far above any stress): `tables` go before the material ([coupling],
// [thermal], [mechanics]), `material` adds keys to it, then one block of `cells`
// particles over `size` at temperature `t0`, then `tail` (walls, conditions).
std::string elastic_block(double end_time, const std::string& tables, const std::string& material,
                          const std::string& size, const std::string& cells, double t0, const std::string& tail = "") {
  std::ostringstream s;
  s << "[scene]\nphysics = \"thermomechanical\"\nend_time = " << end_time << "\n"
    << tables << elastic_material() << material << "[[body]]\nname = \"block\"\nmaterial = \"al\"\nmin = [0.0, 0.0]\n"
    << "size = " << size << "\ncells = " << cells << "\ntemperature = " << t0 << "\n"
    << tail;
  return s.str();
}

const std::string convection_to_300K = "[[thermal_bc]]\nkind = \"convection\"\nh = 1000.0\nt_inf = 300.0\n";

std::map<int, double> temperature_by_id(const MechanicsState<2>& s) {
  std::map<int, double> out;
  const auto& t = s.particles.get<Field::Temperature>();
  const auto& id = s.particles.get<Field::ParticleId>();
  for (int j = 0; j < s.particles.real_count(); ++j) out[id[j]] = t[j];
  return out;
}

}  // namespace

TEST(Coupling, MechanicsSceneBuildsNoThermalObject) {
  Simulation sim(elastic_bar_on_wall(-20.0));
  EXPECT_FALSE(sim.state.particles.has(Field::Temperature));
  EXPECT_FALSE(sim.state.particles.has(Field::HeatSourceRate));
  for (const auto& s : sim.plan) {
    EXPECT_EQ(s.name.find("heat"), std::string::npos) << s.name;
    EXPECT_EQ(s.name.find("conduction"), std::string::npos) << s.name;
  }
}

TEST(Coupling, AdiabaticHeatingEqualsTaylorQuinneyWorkPlusViscousHeatPerParticle) {
  CoupledSimulation sim(coupled_bar(-100.0, "", "", true));
  ASSERT_FALSE(sim.coupling->conducting());
  sim.run_until(5e-6);
  const auto& p = sim.state.particles;
  const auto& t = p.get<Field::Temperature>();
  const auto& wp = p.get<Field::PlasticWork>();
  const auto& wv = p.get<Field::ViscousWork>();
  double max_rise = 0.0;
  for (int j = 0; j < p.real_count(); ++j) {
    // c (T - T0) = beta W_p + W_visc: both sides sum the same per-step increments,
    // so they agree to round-off of ~3000 additions (1e-12 relative of the rise).
    const double expected = (0.9 * wp[j] + wv[j]) / 896.0;
    EXPECT_NEAR(t[j] - 293.15, expected, 1e-12 * 293.15 + 1e-10 * expected) << "row " << j;
    max_rise = std::max(max_rise, t[j] - 293.15);
  }
  EXPECT_GT(max_rise, 5.0);  // the test heats: a 100 m/s Al impact warms the face by tens of K
}

TEST(Coupling, AdiabaticHeatingIsExactInTheEnthalpyWithTemperatureDependentHeatCapacity) {
  // c(T) = c0 (1 + s (T - T_ref)), s = 2e-3 1/K: the step adds q to the enthalpy
  // H(T) = c0 (u + s u^2 / 2) exactly, so H(T) - H(T0) = beta W_p + W_visc per particle.
  CoupledSimulation sim(coupled_bar(-100.0, "specific_heat_slope = 2e-3", "", true));
  sim.run_until(5e-6);
  const auto& p = sim.state.particles;
  const auto& t = p.get<Field::Temperature>();
  const auto& wp = p.get<Field::PlasticWork>();
  const auto& wv = p.get<Field::ViscousWork>();
  const ThermalMaterial& mat = sim.scene.thermal_materials[0];
  double worst = 0.0, biggest = 0.0;
  for (int j = 0; j < p.real_count(); ++j) {
    const double added = mat.enthalpy(t[j]) - mat.enthalpy(293.15);
    const double expected = 0.9 * wp[j] + wv[j];
    worst = std::max(worst, std::abs(added - expected));
    biggest = std::max(biggest, expected);
  }
  // Round-off of ~500 enthalpy inversions (each a square root) on H ~ 2e4 J/kg.
  EXPECT_LT(worst, 1e-9 * biggest + 1e-9);
  EXPECT_GT(biggest, 896.0 * 5.0);
}

TEST(Coupling, EnergyLedgerOfACoupledImpactCloses) {
  // Kinetic + elastic (computed independently from the stress) + thermal (sum m c dT)
  // + stored cold work = initial: the mechanics' eq 15 and the heat equation share
  // one source, and conduction moves heat without creating it.
  CoupledSimulation sim(coupled_bar(-100.0), {"coupling.conduction=\"on\""});
  ASSERT_TRUE(sim.coupling->conducting());
  sim.run_until(1e-5);
  const auto [kinetic, elastic] = kinetic_and_elastic_energy(sim.state);
  const HeatLedger l = sim.coupling->ledger();
  const double initial = sim.state.energy.initial_total;
  // The artificial stress's work on the motion came out of the internal energy, not out of
  // heat or the elastic potential: it is its own item of the ledger.
  const double as_work = energy_report(sim.state).artificial_stress_work;
  const double balance = kinetic + elastic + l.thermal + l.cold_work - sim.state.energy.wall_work - as_work;
  EXPECT_GT(l.conduction_intervals, 5);
  EXPECT_NEAR(l.thermal, l.plastic_heat + l.viscous_heat, 1e-6 * l.thermal);  // conduction conserves heat
  // Bound 1%: the hypoelastic stress rate is not part of an elastic potential; the
  // mechanics-only drift of this bar is of that order (README: 0.15-0.3%). Measured
  // 0.26% off with the default scheme (constant viscosity, artificial stress on closer
  // pairs; the viscosity took 67 J/m, 25%), 0.03% with the viscosity switch. The artificial
  // stress's own work is a numerical channel to keep small: measured -0.16 J/m (0.06%)
  // with the default, 4.8 J/m (1.8%) with the switch (3.8% with a floor of 0.1; 0.8% with
  // the seed's scheme).
  std::printf(
      "coupled ledger: kinetic %.3f + elastic %.3f + thermal %.3f + cold %.3f - wall %.3g - artificial stress %.3f"
      " = %.3f J/m of %.3f (%.3f%%); viscous heat %.3f\n",
      kinetic, elastic, l.thermal, l.cold_work, sim.state.energy.wall_work, as_work, balance, initial,
      100.0 * (balance - initial) / initial, l.viscous_heat);
  EXPECT_NEAR(balance, initial, 0.01 * initial)
      << "kinetic " << kinetic << " elastic " << elastic << " thermal " << l.thermal << " cold " << l.cold_work;
  EXPECT_GT(l.thermal, 0.3 * initial);
  EXPECT_LT(std::abs(as_work), 0.03 * initial);
}

TEST(Coupling, FreeBlockGrowsByThePlaneStrainThermalStrain) {
  // A free block heated uniformly by dT = 100 K: in plane strain (eps_zz = 0) the
  // in-plane strain is (1 + nu) alpha dT (3D or plane stress: alpha dT), so the
  // volumetric strain 1 - rho/rho0 is 2 (1 + nu) alpha dT to first order. The block
  // rings about its new size; time means over the interior particles are compared.
  const double alpha = 23.6e-6, dT = 100.0, nu = 0.33;
  auto scene = [](bool corrected) {
    return elastic_block(2e-5,
                         std::string("[mechanics]\nkernel_correction = ") + (corrected ? "true" : "false") +
                             "\n[coupling]\nconduction = \"off\"\n",
                         "specific_heat = 896.0\nexpansion_coefficient = 23.6e-6\n", "[0.004, 0.004]", "[20, 20]",
                         393.15);
  };
  // Interior: ids iy * 20 + ix with 5 <= ix, iy < 15, more than two kernel radii
  // from every free face, where the cut kernel under-reads the strain rate.
  auto measure = [&](bool corrected, double& volumetric, double& growth) {
    CoupledSimulation sim(scene(corrected));
    const auto& rho = sim.state.particles.get<Field::Density>();
    const auto& x = sim.state.particles.get<Field::Position>();
    auto width = [&] {  // mean x of column 14 minus column 5, rows 5..14
      double d = 0.0;
      for (int iy = 5; iy < 15; ++iy) d += x[sim.row_of(iy * 20 + 14)][0] - x[sim.row_of(iy * 20 + 5)][0];
      return d / 10.0;
    };
    auto strain = [&] {
      double sum = 0.0;
      for (int iy = 5; iy < 15; ++iy)
        for (int ix = 5; ix < 15; ++ix) sum += 1.0 - rho[sim.row_of(iy * 20 + ix)] / 2700.0;
      return sum / 100.0;
    };
    const double w0 = width();
    double sv = 0.0, sw = 0.0, duration = 0.0;
    while (sim.state.time < 2e-5) {
      sim.step();
      if (sim.state.time <= 2e-6) continue;
      sv += strain() * sim.state.dt;
      sw += (width() / w0 - 1.0) * sim.state.dt;
      duration += sim.state.dt;
    }
    volumetric = sv / duration;
    growth = sw / duration;
  };
  const double expected = (1.0 + nu) * alpha * dT;
  double vol_plain, growth_plain, vol_corr, growth_corr;
  measure(false, vol_plain, growth_plain);
  measure(true, vol_corr, growth_corr);
  std::printf("free block: expected strain %.4e; plain SPH: volumetric/2 %.4e, growth %.4e; corrected: %.4e, %.4e\n",
              expected, 0.5 * vol_plain, growth_plain, 0.5 * vol_corr, growth_corr);
  // 3%: the density the stress sees (lattice moment within 3% of I, README) and the
  // mean over a finite number of periods.
  EXPECT_NEAR(0.5 * vol_plain, expected, 0.03 * expected);
  EXPECT_NEAR(0.5 * vol_corr, expected, 0.03 * expected);
  // With the corrected gradient the continuity density follows the particles, so
  // the block's size grows by the thermal strain itself.
  EXPECT_NEAR(growth_corr, expected, 0.03 * expected);
}

TEST(Coupling, BlockConfinedAcrossXCarriesTheThermoElasticStress) {
  // Heated by dT between two symmetry planes in x (eps_xx = 0), free in y, plane
  // strain: sigma_yy = 0 gives eps_yy = 3 K alpha dT/(lambda + 2G) and
  //   sigma_xx = -3 K alpha dT 2G/(lambda + 2G).
  const double alpha = 23.6e-6, dT = 100.0;
  const std::string scene =
      elastic_block(2e-5, "[coupling]\nconduction = \"off\"\n",
                    "specific_heat = 896.0\nexpansion_coefficient = 23.6e-6\n", "[0.004, 0.004]", "[20, 20]", 393.15,
                    "[[wall]]\nkind = \"symmetry\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n"
                    "[[wall]]\nkind = \"symmetry\"\npoint = [0.004, 0.0]\nnormal = [-1.0, 0.0]\n");
  CoupledSimulation sim(scene);
  const Material& m = sim.state.materials[0];
  const double k = m.bulk_modulus(), g = m.shear_modulus(), lambda = k - 2.0 * g / 3.0;
  const double expected = -3.0 * k * alpha * dT * 2.0 * g / (lambda + 2.0 * g);
  const auto& x = sim.state.particles.get<Field::Position>();
  const auto& S = sim.state.particles.get<Field::DeviatoricStress>();
  const auto& pr = sim.state.particles.get<Field::Pressure>();
  double sum = 0.0, duration = 0.0;
  while (sim.state.time < 2e-5) {
    sim.step();
    if (sim.state.time < 2e-6) continue;
    double mean = 0.0;
    int count = 0;
    for (int j = 0; j < sim.state.particles.real_count(); ++j)
      if (std::abs(x[j][1] - 0.002) < 0.001) {  // the middle half, away from the free faces
        mean += S[j](0, 0) - pr[j];
        ++count;
      }
    sum += mean / count * sim.state.dt;
    duration += sim.state.dt;
  }
  std::printf("confined block: mean sigma_xx %.4e Pa, thermo-elastic %.4e Pa (%.2f%%)\n", sum / duration, expected,
              100.0 * (sum / duration / expected - 1.0));
  // 5%: free faces in y (cut kernels) and a finite averaging window.
  EXPECT_NEAR(sum / duration, expected, 0.05 * std::abs(expected));
}

TEST(Coupling, SplittingErrorFallsAtFirstOrderInTheCouplingInterval) {
  // Conduction made strong (k x 100: dx^2/alpha = 5.8 us) so that it matters within
  // 8 us while the intervals stay below the diffusion time of one spacing; strength
  // and EOS independent of T so that the mechanics is identical in every run and
  // the temperature differences are the Lie splitting error alone.
  std::vector<std::map<int, double>> fields;
  for (const char* interval : {"1e-6", "5e-7", "2.5e-7"}) {
    CoupledSimulation sim(coupled_bar(-100.0), {"material.0.conductivity=1.67e4", "coupling.conduction=\"on\"",
                                                std::string("coupling.interval=") + interval});
    sim.run_until(8e-6);
    sim.coupling->conduct_to(sim.state.time);
    fields.push_back(temperature_by_id(sim.state));
  }
  auto max_difference = [&](int a, int b) {
    double d = 0.0;
    for (const auto& [id, t] : fields[a]) d = std::max(d, std::abs(t - fields[b].at(id)));
    return d;
  };
  const double d1 = max_difference(0, 1), d2 = max_difference(1, 2);
  const double order = std::log2(d1 / d2);
  std::printf("splitting: max |dT| 1 us vs 0.5 us: %.4g K, 0.5 vs 0.25 us: %.4g K, order %.3f\n", d1, d2, order);
  // Lie splitting (sources over the interval, then conduction over it): first order.
  EXPECT_GT(order, 0.7) << "d1 " << d1 << " K, d2 " << d2 << " K";
  EXPECT_LT(order, 1.5) << "d1 " << d1 << " K, d2 " << d2 << " K";
  EXPECT_LT(d2, 1.0) << "halving 0.5 us -> 0.25 us changes T by < 1 K";
}

TEST(Coupling, CoolingLosesHeatAtTheConvectiveRate) {
  // A warm block at rest, convection on its whole surface: d/dt sum m c T equals
  // -sum h A_j (T_j - T_inf) (trapezoidal over short intervals), and sum A_j, the
  // smoothed-indicator surface, approximates the perimeter.
  const std::string scene = elastic_block(
      1.0, "[thermal]\nsolver = \"cvode_pcg\"\nrelative_tolerance = 1e-9\nabsolute_tolerance = 1e-9\n",
      "conductivity = 167.0\nspecific_heat = 896.0\n", "[0.01, 0.005]", "[40, 20]", 500.0,
      "[[initial_temperature]]\ncenter = [0.005, 0.0025]\nradius = 0.002\ntemperature = 900.0\n" + convection_to_300K);
  CoupledSimulation sim(scene);
  const auto& area = sim.state.particles.get<Field::ConvectionArea>();
  double total_area = 0.0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) total_area += area[j];
  // 3%: 2 V_j |grad chi_h| integrates to the perimeter in the continuum; the
  // lattice sum and the corners cost a few per cent (measured: 2.7% short).
  EXPECT_NEAR(total_area, 0.03, 0.03 * 0.03);
  double t = 0.0, worst = 0.0;
  const double dt = 0.01;
  for (int i = 0; i < 20; ++i) {
    const double q0 = sim.coupling->ledger().surface_heat;
    const double p0 = sim.coupling->boundary_power();
    sim.coupling->conduct_to(t + 0.5 * dt);
    const double pm = sim.coupling->boundary_power();
    sim.coupling->conduct_to(t + dt);
    t += dt;
    const double p1 = sim.coupling->boundary_power();
    const double q1 = sim.coupling->ledger().surface_heat;
    const double simpson = (p0 + 4.0 * pm + p1) / 6.0 * dt;
    worst = std::max(worst, std::abs((q1 - q0) - simpson) / std::abs(simpson));
  }
  // 0.2%: Simpson's rule over 10 ms of a decay whose surface power still changes by
  // 25% within the first interval (the hot spot reaching the surface); CVODE at 1e-9.
  std::printf("cooling: sum A = %.5f m for a perimeter of 0.03 m; worst |dQ - Simpson| %.2e relative\n", total_area,
              worst);
  EXPECT_LT(worst, 0.002);
  EXPECT_LT(sim.coupling->ledger().surface_heat, 0.0);
}

TEST(Coupling, LumpedCoolingOfAWellConductingBlockFollowsTheExponential) {
  // Biot number h L / k = 1000 x 0.005 / 1e5 = 5e-5: the block stays uniform and
  // cools as T - T_inf = (T0 - T_inf) exp(-h P t / (rho c A)) with the true perimeter
  // P = 0.03 m and area A = 5e-5 m^2 (per unit depth): an analytic check of the
  // surface area the SPH surface carries, independent of the code's own areas.
  const std::string scene = elastic_block(1.0, "[thermal]\nrelative_tolerance = 1e-8\nabsolute_tolerance = 1e-8\n",
                                          "conductivity = 1.0e5\nspecific_heat = 896.0\n", "[0.01, 0.005]", "[40, 20]",
                                          500.0, convection_to_300K);
  CoupledSimulation sim(scene);
  sim.coupling->conduct_to(1.0);
  const auto& t = sim.state.particles.get<Field::Temperature>();
  double mean = 0.0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) mean += t[j] / sim.state.particles.real_count();
  const double rate = 1000.0 * 0.03 / (2700.0 * 896.0 * 5e-5);
  const double exact = 300.0 + 200.0 * std::exp(-rate * 1.0);
  std::printf("lumped cooling: mean T %.4f K, exact %.4f K (excess %+.2f%%)\n", mean, exact,
              100.0 * ((mean - 300.0) / (exact - 300.0) - 1.0));
  // 1% of the excess: the SPH surface is 2.7% short of the perimeter (test above),
  // i.e. 0.7% on the excess after rate x t = 0.25.
  EXPECT_NEAR(mean - 300.0, exact - 300.0, 0.01 * (exact - 300.0));
}

TEST(Coupling, KluRefusesAPatternChangedWithoutRestart) {
  ConductionProblem<1> p;
  for (int i = 0; i < 20; ++i) {
    p.position.push_back(Vec<1>((i + 0.5) * 0.05));
    p.mass.push_back(0.05);
    p.density.push_back(1.0);
    p.smoothing_length.push_back(0.065);
    p.conductivity.push_back(1.0);
    p.specific_heat.push_back(1.0);
  }
  std::vector<double> t(20, 0.0);
  t[10] = 1.0;
  p.setup(t);
  HeatSolverOptions o;
  CvodeHeatIntegrator integrator(p, o, 0.0, t.data());
  integrator.advance_to(1e-3, t.data());
  p.setup(t);  // rebuilds the neighbour list: a new pattern version
  EXPECT_THROW(integrator.advance_to(2e-3, t.data()), std::logic_error);
  integrator.restart(1e-3, t.data());
  EXPECT_NO_THROW(integrator.advance_to(2e-3, t.data()));
  EXPECT_EQ(integrator.stats().symbolic_analyses, 2);
}
