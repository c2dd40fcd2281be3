// Axisymmetric (r, z) mechanics (mechanics/geometry.hpp): the rings' masses, the hoop
// strain rate of a uniformly expanding cylinder (v_r = a r exact), a uniform stress
// state balanced everywhere inside (the hoop force and the pair sums cancel), and a
// cooling cylinder against its Bessel series. The reader's refusals are in
// tests/unit/test_scene_parser.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <tuple>

#include "coupling/thermal_coupling.hpp"
#include "io/atomic_file.hpp"
#include "io/scene.hpp"
#include "mechanics/geometry.hpp"
#include "test_support.hpp"

using namespace thermosph;
using namespace thermosph::testing;

namespace {

// A copper cylinder of radius 2 mm and length 4 mm, 20 x 40 particles, at rest, no anvil.
std::string cylinder(const std::string& extra = "") {
  return R"([scene]
geometry = "axisymmetric"
end_time = 1e-6
[mechanics.artificial_stress]
epsilon = 0.0
[[material]]
name = "cu"
density = 8930.0
youngs_modulus = 117.0e9
poisson_ratio = 0.35
yield_stress = 1.0e12
eos = "linear"
[[body]]
name = "bar"
material = "cu"
min = [0.0, 0.0]
size = [0.002, 0.004]
cells = [20, 40]
)" + extra;
}

// Distance of particle j from the nearest free surface of the cylinder (r = R, z = 0, z = L).
double depth(const Vec<2>& x) { return std::min({0.002 - x[0], x[1], 0.004 - x[1]}); }

}  // namespace

TEST(Axisymmetric, RingMassesAddUpToTheCylinderAndTheAxisIsASymmetryPlane) {
  Simulation sim(cylinder());
  const auto& ring = sim.state.particles.get<Field::RingMass>();
  double total = 0.0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) total += ring[j];
  const double exact = 8930.0 * std::numbers::pi * 0.002 * 0.002 * 0.004;  // rho pi R^2 L
  EXPECT_NEAR(total / exact, 1.0, 1e-12);
  ASSERT_EQ(sim.state.walls.size(), 1u);
  EXPECT_TRUE(sim.state.walls[0].symmetry);
  EXPECT_EQ(sim.state.walls[0].normal, Vec<2>(1.0, 0.0));
}

TEST(Axisymmetric, HoopStrainRateOfAUniformlyExpandingCylinderIsExact) {
  // v_r = a r, v_z = 0: L_thth = a everywhere (the kernel average of a constant), and
  // inside the body (full kernel support, the axis mirrored) the corrected planar L_rr is
  // a too, so d rho/dt = -2 a rho; the plane-strain reading would miss the hoop half.
  Simulation sim(cylinder("[mechanics]\nkernel_correction = true\n"));
  const double a = 1.0e3;  // 1/s
  auto& p = sim.state.particles;
  auto& v = p.get<Field::Velocity>();
  const auto& x = p.get<Field::Position>();
  for (int j = 0; j < p.real_count(); ++j) v[j] = Vec<2>(a * x[j][0], 0.0);
  update_neighbours(sim.state);
  evaluate_kernels(sim.state);
  velocity_gradient(sim.state);
  axisymmetric_hoop_rate(sim.state);
  const auto& hoop = p.get<Field::HoopStrainRate>();
  const auto& drho = p.get<Field::DensityRate>();
  const auto& rho = p.get<Field::Density>();
  const auto& grad = p.get<Field::VelocityGradient>();
  int interior = 0;
  for (int j = 0; j < p.real_count(); ++j) {
    EXPECT_NEAR(hoop[j], a, 1e-9 * a) << "particle " << j << " at r = " << x[j][0];
    if (depth(x[j]) < 3.0 * 1.3e-4) continue;  // two kernel radii from the free surfaces
    ++interior;
    EXPECT_NEAR(grad[j](0, 0), a, 1e-9 * a) << "r = " << x[j][0];
    EXPECT_NEAR(drho[j] / rho[j], -2.0 * a, 1e-9 * a) << "r = " << x[j][0];
  }
  EXPECT_GT(interior, 100);
}

TEST(Axisymmetric, UniformStressIsInEquilibriumInsideTheCylinder) {
  // sigma_rr = sigma_thth = -p + s, sigma_zz = -p - 2 s, sigma_rz = 0 uniform: div sigma = 0
  // in cylindrical coordinates, so every particle with its full support (the axis
  // mirrored; not the free surfaces) must have zero acceleration: the hoop force
  // (S_rr - S_thth)/(rho r) vanishes and the planar pair sums cancel on the lattice.
  Simulation sim(cylinder());
  auto& p = sim.state.particles;
  auto& pressure = p.get<Field::Pressure>();
  auto& S = p.get<Field::DeviatoricStress>();
  const double pr = 1.0e9, s = 2.0e8;
  for (int j = 0; j < p.real_count(); ++j) {
    pressure[j] = pr;
    S[j] = Mat3::Zero();
    S[j](0, 0) = S[j](2, 2) = s;
    S[j](1, 1) = -2.0 * s;
  }
  update_neighbours(sim.state);
  refresh_ghosts(sim.state);
  velocity_gradient(sim.state);
  compute_forces(sim.state);
  axisymmetric_hoop_forces(sim.state);
  const auto& a = p.get<Field::Acceleration>();
  const auto& x = p.get<Field::Position>();
  // Scale: the acceleration one spacing of stress gradient would give, (p / rho) / dr.
  const double scale = pr / 8930.0 / 1e-4;
  int checked = 0;
  double worst = 0.0;
  for (int j = 0; j < p.real_count(); ++j) {
    if (depth(x[j]) < 3.0 * 1.3e-4) continue;
    ++checked;
    worst = std::max(worst, a[j].norm() / scale);
  }
  EXPECT_GT(checked, 100);
  EXPECT_LT(worst, 1e-10);
  // Off the lattice's symmetry the hoop force matters: S_rr != S_thth gives exactly
  // (S_rr - S_thth)/(rho r) on a particle whose pair sums cancel.
  for (int j = 0; j < p.real_count(); ++j) S[j](2, 2) = 0.0;  // now S_rr - S_thth = s
  refresh_ghosts(sim.state);
  compute_forces(sim.state);
  axisymmetric_hoop_forces(sim.state);
  for (int j = 0; j < p.real_count(); ++j) {
    if (depth(x[j]) < 3.0 * 1.3e-4) continue;
    EXPECT_NEAR(a[j][0], s / (8930.0 * x[j][0]), 1e-9 * s / (8930.0 * x[j][0])) << "r = " << x[j][0];
  }
}

namespace {

// theta / theta_0 of a long cylinder (radius R, insulated ends) cooled by convection
// at Biot number bi, from a uniform start: the Bessel series
//   sum_n C_n exp(-lambda_n^2 Fo) J0(lambda_n r/R),  lambda_n J1(lambda_n) = Bi J0(lambda_n),
//   C_n = (2 / lambda_n) J1(lambda_n) / (J0(lambda_n)^2 + J1(lambda_n)^2),  Fo = alpha t / R^2.
// r_over_R < 0: the mean over the cross-section, sum_n 4 Bi^2 / (l^2 (l^2 + Bi^2)) exp(-l^2 Fo).
// The first 40 roots lambda_n at Biot number bi (found once per bi: the tests evaluate
// the series at every particle).
const std::vector<double>& cylinder_roots(double bi) {
  static std::map<double, std::vector<double>> cache;
  auto [it, fresh] = cache.try_emplace(bi);
  if (!fresh) return it->second;
  auto root_function = [&](double l) { return l * std::cyl_bessel_j(1.0, l) - bi * std::cyl_bessel_j(0.0, l); };
  for (int n = 0; n < 40; ++n) {
    // lambda_n lies between the n-th zeros of J1 and J0 ahead of it: bracket on a grid.
    double lo = n == 0 ? 1e-9 : std::numbers::pi * n, hi = lo + std::numbers::pi;
    double a = lo, fa = root_function(a);
    for (double b = lo + 0.01; b <= hi; b += 0.01) {
      const double fb = root_function(b);
      if (fa * fb <= 0.0) {
        lo = a;
        hi = b;
        break;
      }
      a = b;
      fa = fb;
    }
    it->second.push_back(bisect_root(root_function, lo, hi));
  }
  return it->second;
}

double cooling_cylinder(double r_over_R, double fourier, double bi) {
  double sum = 0.0;
  for (double l : cylinder_roots(bi)) {
    const double j0 = std::cyl_bessel_j(0.0, l), j1 = std::cyl_bessel_j(1.0, l);
    const double decay = std::exp(-l * l * fourier);
    sum += r_over_R < 0.0 ? 4.0 * bi * bi / (l * l * (l * l + bi * bi)) * decay
                          : 2.0 / l * j1 / (j0 * j0 + j1 * j1) * decay * std::cyl_bessel_j(0.0, l * r_over_R);
  }
  return sum;
}

// A steel cylinder, R = 10 mm, 5 mm long, at 400 K, cooled by convection on its mantle
// to 300 K: h R / k = 1. Its ends are insulated by `ends` (walls or mirror conditions).
std::string cooling_cylinder_body(int cells_r, const std::string& ends) {
  const int cells_z = cells_r / 2;
  return R"([[body]]
name = "bar"
material = "steel"
min = [0.0, 0.0]
size = [0.01, 0.005]
cells = [)" +
         std::to_string(cells_r) + ", " + std::to_string(cells_z) + R"(]
temperature = 400.0
[[thermal_bc]]
kind = "convection"
h = 5000.0
t_inf = 300.0
)" + ends;
}

constexpr double kCylinderRadius = 0.01, kSteelDiffusivity = 50.0 / (7800.0 * 500.0);
/// The time at which the cylinder reaches Fourier number 0.2, s.
constexpr double kFourier02 = 0.2 * kCylinderRadius * kCylinderRadius / kSteelDiffusivity;

// Conduction alone (the particles at rest, two rigid free-slip walls at the ends) to
// Fourier number 0.2, against the series.
CoolingResult cool(const std::string& geometry, int cells_r) {
  CoupledSimulation sim(steel_cooling_scene(geometry) +
                        cooling_cylinder_body(cells_r,
                                              "[[wall]]\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n"
                                              "[[wall]]\npoint = [0.0, 0.005]\nnormal = [0.0, -1.0]\n"));
  sim.coupling->conduct_to(kFourier02);
  const auto& p = sim.state.particles;
  const auto& x = p.get<Field::Position>();
  const auto& m = conserved_mass(sim.state);
  return cooling_error(
      p.real_count(), p.get<Field::Temperature>().data(),
      [&](int j) { return 300.0 + 100.0 * cooling_cylinder(x[j][0] / kCylinderRadius, 0.2, 1.0); },
      [&](int j) { return m[j]; }, 300.0 + 100.0 * cooling_cylinder(-1.0, 0.2, 1.0));
}

// The cylinder as a thermal-only scene: the particles fixed, the two end planes
// insulated mirror conditions, the axis added by the reader. `overrides` as --set.
template <int D>
CoolingResult cool_thermal_only(int cells_r, const std::vector<std::string>& overrides = {}) {
  const std::string mirror = "[[thermal_bc]]\nkind = \"insulated\"\npoint = [0.0, ";
  ThermalProblem<D> run(steel_thermal_scene("axisymmetric") +
                            cooling_cylinder_body(cells_r, mirror + "0.0]\nnormal = [0.0, 1.0]\n" + mirror +
                                                               "0.005]\nnormal = [0.0, -1.0]\n"),
                        overrides);
  run.run_to(kFourier02);
  const auto& x = run.problem.position;
  return cooling_error(
      run.problem.size(), run.temperature.data(),
      [&](int j) {
        const double r = D == 2 ? x[j][0] : std::hypot(x[j][0], x[j][D - 1]);  // revolved about y
        return 300.0 + 100.0 * cooling_cylinder(r / kCylinderRadius, 0.2, 1.0);
      },
      [&](int j) { return run.problem.heat_mass(j); }, 300.0 + 100.0 * cooling_cylinder(-1.0, 0.2, 1.0));
}

}  // namespace

TEST(Axisymmetric, CylinderCoolsAsTheBesselSeriesSays) {
  // 100 K of cooling to Fo = 0.2 at Bi = 1, conduction alone (the coupled path's
  // operator with ring weights). Measured: worst error 1.88 / 1.01 K, RMS 1.37 / 0.74 K
  // at 10 / 20 particles across the radius (first order: the surface exchange's area
  // estimate), the ring-weighted mean 0.50 / 0.47 K low; the same particles read as
  // plane strain (a slab cooled from one face) are up to 25.7 K off the cylinder.
  const CoolingResult coarse = cool("axisymmetric", 10), fine = cool("axisymmetric", 20);
  const CoolingResult planar = cool("plane_strain", 20);
  EXPECT_LT(fine.worst, 1.2) << "rms " << fine.rms;
  EXPECT_LT(fine.rms, 0.6 * coarse.rms) << coarse.rms << " -> " << fine.rms;
  EXPECT_LT(std::abs(fine.mean_error), 0.6);
  EXPECT_GT(planar.worst, 10.0);
}

TEST(Axisymmetric, ThermalOnlyCylinderCoolsAsTheBesselSeriesSays) {
  // The cooling cylinder as a thermal scene (scene.physics = "thermal"): the same ring
  // operator on fixed particles, its mantle's exchange area taken from the lattice
  // faces at r_face (2 pi r_face dz per ring). And the same file revolved into 3D
  // (--set scene.geometry=3d: a cylinder on a cubic lattice, the end planes mirrored).
  const CoolingResult coarse = cool_thermal_only<2>(10), fine = cool_thermal_only<2>(20);
  const CoolingResult revolved = cool_thermal_only<3>(10, {"scene.geometry=3d"});
  std::printf(
      "thermal-only cylinder: worst %.3f / %.3f K, RMS %.3f / %.3f K, mean %.3f / %.3f K (10 / 20 across); "
      "revolved 3D (10): worst %.3f, RMS %.3f, mean %.3f K\n",
      coarse.worst, fine.worst, coarse.rms, fine.rms, coarse.mean_error, fine.mean_error, revolved.worst, revolved.rms,
      revolved.mean_error);
  EXPECT_LT(fine.worst, 1.2) << "rms " << fine.rms;
  EXPECT_LT(fine.rms, 0.6 * coarse.rms) << coarse.rms << " -> " << fine.rms;
  EXPECT_LT(std::abs(fine.mean_error), 0.6);
  EXPECT_LT(revolved.worst, 3.0);
}

namespace {

// theta / theta_0 in a slab 0 <= z <= L, insulated at z = 0, cooled by convection at
// z = L at Biot number bi = h L / k, from a uniform start:
//   sum_n C_n exp(-zeta_n^2 Fo) cos(zeta_n z / L),  zeta_n tan zeta_n = Bi,
//   C_n = 4 sin zeta_n / (2 zeta_n + sin 2 zeta_n),  Fo = alpha t / L^2;
// z_over_L < 0: the mean over the slab, sum_n C_n sin(zeta_n) / zeta_n exp(-zeta_n^2 Fo).
// The first 60 roots zeta_n at Biot number bi (found once per bi, as cylinder_roots).
const std::vector<double>& slab_roots(double bi) {
  static std::map<double, std::vector<double>> cache;
  auto [it, fresh] = cache.try_emplace(bi);
  if (!fresh) return it->second;
  auto f = [&](double z) { return z * std::sin(z) - bi * std::cos(z); };  // (zeta tan zeta - Bi) cos zeta
  for (int n = 0; n < 60; ++n) {
    const double lo = n * std::numbers::pi + 1e-12, hi = n * std::numbers::pi + 0.5 * std::numbers::pi - 1e-12;
    it->second.push_back(bisect_root(f, lo, hi));
  }
  return it->second;
}

double cooling_slab(double z_over_L, double fourier, double bi) {
  double sum = 0.0;
  for (double z : slab_roots(bi))
    sum += 4.0 * std::sin(z) / (2.0 * z + std::sin(2.0 * z)) * std::exp(-z * z * fourier) *
           (z_over_L < 0.0 ? std::sin(z) / z : std::cos(z * z_over_L));
  return sum;
}

// cases/quench_cylinder.toml as shipped (with `overrides`), run to its end time, against
// the product solution (T - 300) / 800 = C(r/R, alpha t/R^2, hR/k) P(z/L, alpha t/L^2, hL/k).
template <int D>
CoolingResult quench(const std::vector<std::string>& overrides) {
  ThermalProblem<D> run(read_file_text(std::string(THERMOSPH_CASES_DIR) + "/quench_cylinder.toml"), overrides);
  const double t = run.scene.end_time, radius = 0.01, height = 0.04, k = 45.0, h = 2000.0;
  const double alpha = k / (7850.0 * 490.0);
  run.run_to(t);
  const auto& x = run.problem.position;
  auto exact = [&](double r, double z) {
    return 300.0 + 800.0 * cooling_cylinder(r / radius, alpha * t / (radius * radius), h * radius / k) *
                       cooling_slab(z / height, alpha * t / (height * height), h * height / k);
  };
  // The mean: the cylinder's and the slab's means multiply too.
  const double mean = 300.0 + 800.0 * cooling_cylinder(-1.0, alpha * t / (radius * radius), h * radius / k) *
                                  cooling_slab(-1.0, alpha * t / (height * height), h * height / k);
  return cooling_error(
      run.problem.size(), run.temperature.data(),
      [&](int j) { return D == 2 ? exact(x[j][0], x[j][1]) : exact(std::hypot(x[j][0], x[j][D - 1]), x[j][1]); },
      [&](int j) { return run.problem.heat_mass(j); }, mean);
}

}  // namespace

TEST(Axisymmetric, QuenchedCylinderCaseMatchesTheProductSolution) {
  // The shipped thermal case: 800 K of cooling on the mantle and the top, the base
  // insulated, to alpha t / R^2 = 1.4; at resolution 0.5 and 1 (400 / 1 600 rings) and
  // revolved into 3D at 0.5 (12 560 particles).
  const CoolingResult coarse = quench<2>({"sph.resolution=0.5"}), fine = quench<2>({});
  const CoolingResult three = quench<3>({"scene.geometry=3d", "sph.resolution=0.5"});
  // Its quarter behind the two symmetry planes (insulated mirrors) is the whole cylinder
  // (measured: the same errors to 1e-4 K; the heat content x 4 to 4e-7).
  const CoolingResult quarter = quench<3>({"scene.geometry=3d", "sph.resolution=0.5", "scene.revolve=\"quarter\""});
  std::printf("quench_cylinder 3D quarter (%d): worst %.4f, RMS %.4f, mean %.4f K\n", quarter.particles, quarter.worst,
              quarter.rms, quarter.mean_error);
  EXPECT_EQ(4 * quarter.particles, three.particles);
  EXPECT_NEAR(quarter.worst, three.worst, 0.01);
  EXPECT_NEAR(quarter.rms, three.rms, 0.01);
  EXPECT_NEAR(quarter.mean_error, three.mean_error, 0.01);
  std::printf(
      "quench_cylinder: worst %.3f / %.3f K, RMS %.3f / %.3f K, mean %.3f / %.3f K (%d / %d rings); "
      "3D (%d): worst %.3f, RMS %.3f, mean %.3f K\n",
      coarse.worst, fine.worst, coarse.rms, fine.rms, coarse.mean_error, fine.mean_error, coarse.particles,
      fine.particles, three.particles, three.worst, three.rms, three.mean_error);
  // Measured: worst 8.03 / 4.08 K, RMS 7.24 / 3.76 K, mean 6.8 / 3.6 K too cool (first
  // order: a surface particle's own temperature, not the face's, drives the exchange);
  // 3D at 0.5: worst 5.36 K, RMS 4.66 K.
  EXPECT_LT(fine.worst, 4.5);
  EXPECT_LT(fine.rms, 0.6 * coarse.rms);
  EXPECT_LT(std::abs(fine.mean_error), 4.0);
  EXPECT_LT(three.worst, 6.0);
  EXPECT_LT(three.rms, coarse.rms);
}

TEST(Axisymmetric, ParticlesNextToTheAxisStayFiniteAndOffIt) {
  // The copper cylinder above, plastic (yield 400 MPa), hits a rigid anvil at 227 m/s;
  // 4 us later the impact face has flowed outwards. No particle sits on the axis (the
  // lattice starts at dr/2 and the axis mirror holds v_r = 0 there), and none may cross
  // it or leave its column's order: the innermost column stays between the axis and the
  // second column, every value finite.
  Simulation sim(cylinder("velocity = [0.0, -227.0]\n[[wall]]\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n"),
                 {"material.0.yield_stress=0.4e9", "material.0.tangent_modulus=0.1e9"});
  const int cells_r = 20;
  sim.run_until(4e-6);
  const auto& p = sim.state.particles;
  const auto& x = p.get<Field::Position>();
  const auto& v = p.get<Field::Velocity>();
  const auto& id = p.get<Field::ParticleId>();
  const auto& eps = p.get<Field::EffectivePlasticStrain>();
  const double dr = 1e-4;
  double r_min = 1e300, eps_axis = 0.0;
  int crossed = 0, columns = 0;
  for (int j = 0; j < p.real_count(); ++j) {
    ASSERT_TRUE(x[j].allFinite() && v[j].allFinite()) << "id " << id[j];
    r_min = std::min(r_min, x[j][0]);
    if (id[j] % cells_r != 0) continue;  // the innermost column: ids 0, 20, 40, ... (row-major lattice)
    ++columns;
    eps_axis = std::max(eps_axis, eps[j]);
    const int next = sim.row_of(id[j] + 1);  // the same row's second column
    crossed += !(x[j][0] > 0.0 && x[j][0] < x[next][0]);
  }
  std::printf("axis: smallest r %.3f dr, innermost column's peak eps_p %.3f\n", r_min / dr, eps_axis);
  EXPECT_EQ(columns, 40);
  EXPECT_EQ(crossed, 0);
  EXPECT_GT(r_min, 0.25 * dr);
  EXPECT_GT(eps_axis, 0.1);  // the face centre has flowed plastically
}

namespace {

// What a kept Verlet list misses now: pairs closer than the support that it does not
// list (against a list built afresh over the current real and ghost rows), and ghosts
// the walls need (a real particle within the support of a ghost wall, or of two
// perpendicular free-slip ones for the corner ghost) that the ghost set does not hold.
struct VerletAudit {
  long pairs = 0;
  int missing_pairs = 0, missing_ghosts = 0;
};
VerletAudit audit_verlet_list(const MechanicsState<2>& st) {
  VerletAudit out;
  const auto& x = st.particles.get<Field::Position>();
  const int n = st.particles.real_count();
  const double reach = kernel_support(st.options.kernel) * st.particles.get<Field::SmoothingLength>()[0];
  NeighbourList fresh;
  build_neighbour_list<2>(x, n, reach, fresh);
  const auto& kept = st.neighbours;
  for (int j = 0; j < n; ++j) {
    out.pairs += fresh.end(j) - fresh.begin(j);
    const auto first = kept.neighbours.begin() + kept.begin(j), last = kept.neighbours.begin() + kept.end(j);
    for (int e = fresh.begin(j); e < fresh.end(j); ++e)
      out.missing_pairs += !std::binary_search(first, last, fresh.neighbours[e]);
  }
  std::set<std::tuple<int, int, int>> held;  // (parent, first wall, corner wall)
  for (std::size_t i = 0; i < st.ghost_parent.size(); ++i) {
    const int a = st.ghost_wall[i], b = st.ghost_corner_walls[i][0];
    held.insert({st.ghost_parent[i], std::min(a, b < 0 ? a : b), b < 0 ? -1 : std::max(a, b)});
  }
  const int walls = static_cast<int>(st.walls.size());
  auto near = [&](int j, int w) { return (x[j] - st.walls[w].point).dot(st.walls[w].normal) < reach; };
  for (int j = 0; j < n; ++j)
    for (int a = 0; a < walls; ++a) {
      if (st.walls[a].kind != WallKind::Ghost || !near(j, a)) continue;
      out.missing_ghosts += !held.count({j, a, -1});
      for (int b = a + 1; b < walls; ++b)
        if (st.walls[b].kind == WallKind::Ghost && near(j, b) && st.walls[a].slip && st.walls[b].slip &&
            std::abs(st.walls[a].normal.dot(st.walls[b].normal)) <= 1e-12)
          out.missing_ghosts += !held.count({j, a, b});
    }
  return out;
}

}  // namespace

TEST(Axisymmetric, VerletListWithTheFlightTakenOutHoldsEveryPairInReach) {
  // The Verlet test takes the bar's flight out of the displacements (and bounds the
  // ghost pairs by the particles near each wall), so a flying or impacting bar rebuilds
  // less often. It must still hold every pair closer than the support and every ghost
  // the walls need, after every step:
  //  - the Taylor bar, 227 m/s onto its anvil with the axis mirror and the corner ghosts,
  //    2 592 particles to 20 us (the face flows out along the anvil);
  //  - the same bar starting 1 mm above the anvil: in flight no pair changes, and only
  //    the ghost test can see the face arrive (a first version tested only the walls
  //    that held ghosts: measured, 1 rebuild in 618 steps and 106 951 ghost-steps
  //    missing once the face had landed).
  for (const char* start : {"0.0", "1.0e-3"}) {
    Simulation sim(read_file_text(std::string(THERMOSPH_CASES_DIR) + "/taylor_copper.toml"),
                   {"sph.resolution=0.5", "scene.end_time=2e-5", std::string("body.0.min=[0.0, ") + start + "]"});
    auto& st = sim.state;
    int steps = 0, plain_rebuilds = 0;
    VerletAudit total;
    // The plain test (rebuild once any particle moved half the skin) on the same path,
    // by particle id (the run reorders its rows).
    std::map<int, Vec<2>> plain_reference;
    auto plain_reset = [&] {
      const auto& x = st.particles.get<Field::Position>();
      const auto& id = st.particles.get<Field::ParticleId>();
      for (int j = 0; j < st.particles.real_count(); ++j) plain_reference[id[j]] = x[j];
    };
    plain_reset();
    while (st.time < 2e-5) {
      sim.step();
      ++steps;
      const auto& x = st.particles.get<Field::Position>();
      const auto& id = st.particles.get<Field::ParticleId>();
      double moved = 0.0;
      for (int j = 0; j < st.particles.real_count(); ++j)
        moved = std::max(moved, (x[j] - plain_reference[id[j]]).norm());
      if (2.0 * moved > st.skin_distance) {
        ++plain_rebuilds;
        plain_reset();
      }
      const VerletAudit a = audit_verlet_list(st);
      total.pairs += a.pairs;
      total.missing_pairs += a.missing_pairs;
      total.missing_ghosts += a.missing_ghosts;
    }
    std::printf(
        "Verlet list, bar from %s m: %d steps, %ld pairs in reach checked, %d missing, %d ghosts missing; %ld "
        "rebuilds (the plain test: %d)\n",
        start, steps, total.pairs, total.missing_pairs, total.missing_ghosts, st.rebuilds, plain_rebuilds);
    EXPECT_EQ(total.missing_pairs, 0);
    EXPECT_EQ(total.missing_ghosts, 0);
    EXPECT_GT(steps, 500);
    EXPECT_LT(st.rebuilds, 0.9 * plain_rebuilds);  // measured at 0: 134 against 159 (0.84)
  }
}
