// The speed paths against the general forms they replace (issue 9): the plane-strain
// stress update in components (the many-lane loop and the per-row one) against jaumann_trial_stress + j2_radial_return
// + the EOS and eq 15's energy in 3x3 form, and the kernel values written by the fused half-list velocity-gradient pass
// against the full cache; the plan's row-local steps fused into sweeps (sph/step.hpp, as
// the program runs them) against the plan step by step.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "io/atomic_file.hpp"
#include "mechanics/passes.hpp"
#include "scoped_threads.hpp"
#include "test_support.hpp"

namespace thermosph {
namespace {

using testing::Simulation;

double relative(double a, double b) { return std::abs(a - b) / std::max(1.0, std::max(std::abs(a), std::abs(b))); }

// Random velocity gradients, in-plane deviatoric stresses near the yield surface, plastic
// strains and pressures on every particle; one update_stress; each particle compared with
// the general 3x3 update. Some particles yield (q* above sigma_y), some stay elastic.
// One isothermal material everywhere takes the many-lane loop; with a second body of
// another material in the scene (no particles: it only makes the materials differ) the
// update takes the per-row loop. Both are checked, and the many-lane loop at T (a
// softening, melting, expanding bilinear material: rows from 293 to 950 K, some above
// the 900 K melt) against radial_return and the EOS at T.
void check_plane_strain_update(bool mixed_materials, bool at_temperature = false) {
  Simulation sim(testing::bar_on_wall(-50.0, testing::seed_aluminium_material()));
  auto& s = sim.state;
  auto& p = s.particles;
  const int n = p.real_count();
  if (mixed_materials) {
    s.materials.push_back(s.materials[0]);
    s.bodies.push_back(s.bodies[0]);
    s.bodies.back().material = 1;
  }
  if (at_temperature) {
    s.materials[0].thermal_softening = 1e-3;  // 1/K
    s.materials[0].melt_temperature = 900.0;  // K
    s.materials[0].expansion_coefficient = 23.6e-6;
    p.allocate(Field::Temperature);
  }
  const Material& mat = s.materials[0];
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto& grad = p.get<Field::VelocityGradient>();
  auto& S = p.get<Field::DeviatoricStress>();
  auto& pr = p.get<Field::Pressure>();
  auto& rho = p.get<Field::Density>();
  auto& eps = p.get<Field::EffectivePlasticStrain>();
  auto& e = p.get<Field::InternalEnergy>();
  for (int j = 0; j < n; ++j) {
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) grad[j](a, b) = 2e5 * u(rng);  // 1/s
    const double sxx = 80e6 * u(rng), syy = 80e6 * u(rng), sxy = 50e6 * u(rng);
    S[j] = Mat3::Zero();
    S[j](0, 0) = sxx;
    S[j](1, 1) = syy;
    S[j](2, 2) = -(sxx + syy);
    S[j](0, 1) = S[j](1, 0) = sxy;
    pr[j] = 300e6 * u(rng);
    rho[j] = mat.density * (1.0 + 0.01 * u(rng));
    eps[j] = 0.1 * (1.0 + u(rng));
    e[j] = 1e4 * (1.0 + u(rng));
    if (at_temperature) p.get<Field::Temperature>()[j] = 621.5 + 328.5 * u(rng);
  }
  s.dt = 1e-8;
  const auto S0 = S;
  const auto pr0 = pr;
  const auto eps0 = eps;
  const auto e0 = e;
  const auto wp0 = p.get<Field::PlasticWork>();
  update_stress(s);
  int yielded = 0, melted = 0;
  for (int j = 0; j < n; ++j) {
    const double t_j = at_temperature ? p.get<Field::Temperature>()[j] : mat.reference_temperature;
    const Mat3 l = embed3<2>(grad[j]);
    const Mat3 d = 0.5 * (l + l.transpose());
    const Mat3 trial = jaumann_trial_stress(S0[j], l, mat.shear_modulus(), s.dt);
    const ReturnMapping r =
        at_temperature ? radial_return(trial, eps0[j], t_j, s.dt, mat) : j2_radial_return(trial, eps0[j], mat);
    yielded += r.plastic_strain_increment > 0.0;
    melted += r.melted;
    const double p_new = at_temperature ? eos_pressure(mat, rho[j], e0[j], t_j) : eos_pressure(mat, rho[j], e0[j]);
    const Mat3 sigma_old = S0[j] - pr0[j] * Mat3::Identity(),
               sigma_new = r.deviatoric_stress - p_new * Mat3::Identity();
    const double e_new = e0[j] + s.dt * (0.5 * (sigma_old + sigma_new)).cwiseProduct(d).sum() / rho[j];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) ASSERT_LT(std::abs(S[j](a, b) - r.deviatoric_stress(a, b)), 1e-12 * 200e6) << j;
    EXPECT_LT(relative(eps[j], eps0[j] + r.plastic_strain_increment), 1e-13) << j;
    EXPECT_LT(relative(pr[j], p_new), 1e-13) << j;
    EXPECT_LT(relative(e[j], e_new), 1e-12) << j;
    EXPECT_LT(relative(p.get<Field::PlasticWork>()[j], wp0[j] + r.plastic_work_density / rho[j]), 1e-12) << j;
    EXPECT_LT(relative(p.get<Field::SoundSpeed>()[j], mat.longitudinal_speed(rho[j])), 1e-14) << j;
  }
  // Both branches of the return were exercised.
  EXPECT_GT(yielded, n / 10);
  EXPECT_LT(yielded, n - n / 10);
  if (at_temperature) {
    EXPECT_GT(melted, n / 20);
  }
}

TEST(FastPaths, PlaneStrainStressUpdateEqualsTheGeneralForm) { check_plane_strain_update(false); }
TEST(FastPaths, PlaneStrainStressUpdateOfMixedMaterialsEqualsTheGeneralForm) { check_plane_strain_update(true); }
TEST(FastPaths, PlaneStrainStressUpdateAtTemperatureEqualsTheGeneralForm) { check_plane_strain_update(false, true); }

// After a few steps of bar_wall's impact (ghost wall, artificial stress), the fused pass
// has written the upper entries; completing the lower ones must give exactly the full
// cache that evaluate_pair_kernel computes from the same positions.
TEST(FastPaths, FusedKernelValuesEqualTheFullCache) {
  Simulation sim(testing::bar_on_wall(-50.0, testing::seed_aluminium_material()));
  for (int i = 0; i < 20; ++i) sim.step();
  auto& s = sim.state;
  ASSERT_FALSE(s.kernel.lower_current);  // only the upper half was written by the step
  PairKernel<2> fused = s.kernel;
  complete_lower_entries(s.neighbours, fused);
  EXPECT_TRUE(fused.lower_current);
  PairKernel<2> full;
  evaluate_pair_kernel<2>(s.options.kernel, s.particles.get<Field::Position>(),
                          s.particles.get<Field::SmoothingLength>(), s.neighbours, full);
  ASSERT_EQ(fused.w.size(), full.w.size());
  int nonzero = 0;
  for (std::size_t e = 0; e < full.w.size(); ++e) {
    ASSERT_EQ(fused.w[e], full.w[e]) << e;  // bit for bit: one row loop computes both
    ASSERT_EQ(fused.grad_w[e][0], full.grad_w[e][0]) << e;
    ASSERT_EQ(fused.grad_w[e][1], full.grad_w[e][1]) << e;
    nonzero += full.w[e] > 0.0;
  }
  for (int j = 0; j < s.neighbours.rows(); ++j) ASSERT_EQ(fused.w_self[j], full.w_self[j]);
  EXPECT_GT(nonzero, static_cast<int>(full.w.size()) / 2);
  // The mirror relation itself: W symmetric, grad W antisymmetric.
  for (std::size_t e = 0; e < full.w.size(); ++e) {
    const int m = s.neighbours.mirror[e];
    if (m < 0) continue;
    ASSERT_EQ(full.w[m], full.w[e]);
    ASSERT_EQ(full.grad_w[m][0], -full.grad_w[e][0]);
  }
}

// Every allocated field of every row (ghosts included), byte for byte.
template <int D>
void expect_same_rows(const MechanicsState<D>& a, const MechanicsState<D>& b) {
  ASSERT_EQ(a.particles.size(), b.particles.size());
  ASSERT_EQ(a.step, b.step);
  ASSERT_EQ(a.time, b.time);
  ASSERT_EQ(a.dt, b.dt);
  int compared = 0;
  for (int f = 0; f < static_cast<int>(Field::Count); ++f) {
    const Field field = static_cast<Field>(f);
    if (!a.particles.has(field)) continue;
    ASSERT_TRUE(b.particles.has(field));
    auto& pa = const_cast<ParticleStore<D>&>(a.particles);
    auto& pb = const_cast<ParticleStore<D>&>(b.particles);
    const std::size_t bytes = pa.row_bytes(field) * static_cast<std::size_t>(pa.size());
    EXPECT_EQ(std::memcmp(pa.row_data(field), pb.row_data(field), bytes), 0) << field_info(field).vtk_name;
    ++compared;
  }
  EXPECT_GT(compared, 15);
  EXPECT_EQ(a.energy.wall_work, b.energy.wall_work);
}

// Each shipped case (total Lagrangian on a rigid ghost wall, two bars in contact, the
// updated-Lagrangian bar, the coupled bar) stepped through its impact with the plan as
// built and with its row-local steps fused (chunks of 64 rows, so every thread's block
// has several), on 2 threads: the same bytes in every field. With a part's rows swept
// before the parts ahead of it (or a finish taken early) they differ at the first step.
template <class Sim>
void check_fused_plan(const std::string& case_file, double until) {
  const testing::ScopedThreads two(2);
  const std::string text = read_file_text(std::string(THERMOSPH_CASES_DIR) + "/" + case_file);
  Sim plain(text, {"output.vtk=false"}), fused(text, {"output.vtk=false"});
  const std::size_t steps = fused.plan.size();
  fused.plan = fuse_row_steps(std::move(fused.plan), 64);
  ASSERT_LT(fused.plan.size(), steps - 1) << "at least two sweeps of three or more steps";
  while (plain.state.time < until) {
    plain.step();
    fused.step();
  }
  EXPECT_GT(plain.state.step, 50);
  expect_same_rows(plain.state, fused.state);
}

TEST(FastPaths, FusedRowStepsAreThePlanStepByStepBitForBit) {
  check_fused_plan<Simulation>("bar_wall.toml", 4e-6);
  check_fused_plan<Simulation>("two_bars.toml", 2e-6);
  check_fused_plan<Simulation>("bar_wall_ul.toml", 4e-6);
}

TEST(FastPaths, FusedRowStepsOfACoupledPlanAreThePlanStepByStepBitForBit) {
  check_fused_plan<testing::CoupledSimulation>("bar_wall_thermal.toml", 4e-6);
}

}  // namespace
}  // namespace thermosph
