// Patch tests: a linear velocity field gives the exact velocity gradient with the
// kernel correction (everywhere, free surface included); plain SPH gives G M^T with
// M the discrete kernel moment (within a few percent of I in the interior); and a
// uniform stress gives no force on interior particles.
#include <gtest/gtest.h>

#include "mechanics/passes.hpp"
#include "test_support.hpp"

using namespace thermosph;
using thermosph::testing::Simulation;

namespace {

std::string block(const std::string& extra = "") {
  return R"([scene]
end_time = 1e-6
[[body]]
name = "block"
material = "al"
min = [0.0, 0.0]
size = [0.004, 0.003]
cells = [40, 30]
)" + thermosph::testing::elastic_material() +
         extra;
}

bool interior(const Vec<2>& x, double margin) {
  return x[0] > margin && x[0] < 0.004 - margin && x[1] > margin && x[1] < 0.003 - margin;
}

void impose_linear_velocity(MechanicsState<2>& s, const Mat<2>& g) {
  auto& v = s.particles.get<Field::Velocity>();
  const auto& x = s.particles.get<Field::Position>();
  for (int j = 0; j < s.particles.real_count(); ++j) v[j] = g * x[j];
  evaluate_kernels(s);
  velocity_gradient(s);
}

}  // namespace

TEST(PatchTest, PlainSphGradientIsTheLatticeMomentTimesTheExactOne) {
  Simulation sim(block());
  Mat<2> g;
  g << 120.0, -35.0, 80.0, -60.0;  // 1/s: stretch, shear and spin
  impose_linear_velocity(sim.state, g);
  const auto& s = sim.state;
  const auto& x = s.particles.get<Field::Position>();
  const auto& l = s.particles.get<Field::VelocityGradient>();
  const auto& m = s.particles.get<Field::Mass>();
  const auto& rho = s.particles.get<Field::Density>();
  const double margin = 2.0 * 1.3 * 1e-4 * 1.01;  // one kernel support from the free surface
  int checked = 0;
  for (int j = 0; j < s.particles.real_count(); ++j) {
    Mat<2> moment = Mat<2>::Zero();
    for (int e = s.neighbours.begin(j); e < s.neighbours.end(j); ++e) {
      const int k = s.neighbours.neighbours[e];
      moment += (m[k] / rho[j]) * s.kernel.grad_w[e] * (x[k] - x[j]).transpose();
    }
    ASSERT_NEAR((l[j] - g * moment.transpose()).norm(), 0.0, 1e-9 * g.norm());
    if (!interior(x[j], margin)) continue;
    ++checked;
    // Interior: the moment is diagonal by lattice symmetry and within 3% of I.
    EXPECT_NEAR(moment(0, 1), 0.0, 1e-12);
    EXPECT_LT((moment - Mat<2>::Identity()).norm(), 0.03);
  }
  EXPECT_GT(checked, 300);
}

TEST(PatchTest, KernelCorrectionMakesTheGradientExactEverywhere) {
  Simulation sim(block("[mechanics]\nkernel_correction = true\n"));
  Mat<2> g;
  g << 120.0, -35.0, 80.0, -60.0;
  impose_linear_velocity(sim.state, g);
  const auto& l = sim.state.particles.get<Field::VelocityGradient>();
  double worst = 0.0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j) worst = std::max(worst, (l[j] - g).norm());
  EXPECT_LT(worst, 1e-8 * g.norm());
  // Without the correction the surface rows are wrong by O(1): the option matters.
  Simulation plain(block());
  impose_linear_velocity(plain.state, g);
  const auto& lp = plain.state.particles.get<Field::VelocityGradient>();
  double worst_plain = 0.0;
  for (int j = 0; j < plain.state.particles.real_count(); ++j) worst_plain = std::max(worst_plain, (lp[j] - g).norm());
  EXPECT_GT(worst_plain, 0.1 * g.norm());
}

TEST(PatchTest, UniformStressGivesNoInteriorForce) {
  Simulation sim(block("[mechanics.artificial_stress]\nepsilon = 0.0\n"));
  auto& s = sim.state;
  auto& S = s.particles.get<Field::DeviatoricStress>();
  auto& p = s.particles.get<Field::Pressure>();
  Mat3 dev = Mat3::Zero();
  dev(0, 0) = 40e6;
  dev(1, 1) = -10e6;
  dev(2, 2) = -30e6;
  dev(0, 1) = dev(1, 0) = 25e6;
  for (int j = 0; j < s.particles.real_count(); ++j) {
    S[j] = dev;
    p[j] = 75e6;
  }
  auto& v = s.particles.get<Field::Velocity>();
  for (auto& vj : v) vj.setZero();
  evaluate_kernels(s);
  compute_forces(s);
  const auto& x = s.particles.get<Field::Position>();
  const auto& a = s.particles.get<Field::Acceleration>();
  // Scale of one pair term: |sigma| / (rho h); interior sums cancel to round-off.
  const double scale = 100e6 / (2700.0 * 1.3e-4);
  double worst_interior = 0.0, worst_surface = 0.0;
  for (int j = 0; j < s.particles.real_count(); ++j) {
    if (interior(x[j], 2.0 * 1.3e-4 * 1.01))
      worst_interior = std::max(worst_interior, a[j].norm());
    else
      worst_surface = std::max(worst_surface, a[j].norm());
  }
  EXPECT_LT(worst_interior, 1e-10 * scale);
  EXPECT_GT(worst_surface, 1e-2 * scale);  // the free surface is not in equilibrium: the test can tell
}
