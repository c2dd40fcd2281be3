// The mechanics templates in 3D: a lattice block built by hand (scene files are 2D),
// the corrected velocity gradient of a linear field is exact, a uniform stress
// gives no interior force, and a free 3D block under a uniform velocity stays
// stress-free over a few full time steps of the assembled plan.
#include <gtest/gtest.h>

#include "mechanics/plan.hpp"

using namespace thermosph;

namespace {
MechanicsState<3> block(int cells, double dx, bool correction) {
  MechanicsState<3> s;
  s.options.kernel_correction = correction;
  Material m;
  m.name = "al";
  m.density = 2700;
  m.youngs_modulus = 68.9e9;
  m.poisson_ratio = 0.33;
  m.yield_stress = 1e12;
  s.materials = {m};
  Body<3> b;
  b.name = "block";
  b.spacing = Vec<3>::Constant(dx);
  b.particle_count = cells * cells * cells;
  s.bodies = {b};
  allocate_mechanics_fields(s);
  s.particles.resize(b.particle_count, 0);
  auto& x = s.particles.get<Field::Position>();
  int j = 0;
  for (int k = 0; k < cells; ++k)
    for (int jy = 0; jy < cells; ++jy)
      for (int i = 0; i < cells; ++i, ++j) {
        x[j] = Vec<3>((i + 0.5) * dx, (jy + 0.5) * dx, (k + 0.5) * dx);
        s.particles.get<Field::ReferencePosition>()[j] = x[j];
        s.particles.get<Field::Mass>()[j] = 2700 * dx * dx * dx;
        s.particles.get<Field::Density>()[j] = 2700;
        s.particles.get<Field::SmoothingLength>()[j] = 1.3 * dx;
        s.particles.get<Field::ParticleId>()[j] = j;
      }
  s.index_of_id.resize(j);
  for (int i = 0; i < j; ++i) s.index_of_id[i] = i;
  return s;
}
}  // namespace

TEST(Mechanics3D, CorrectedGradientIsExactAndUniformStressBalances) {
  const double dx = 1e-4;
  MechanicsState<3> s = block(10, dx, true);
  initialise_mechanics(s);
  Mat<3> g;
  g << 10, -3, 4, 2, -8, 1, -5, 6, 7;
  auto& v = s.particles.get<Field::Velocity>();
  const auto& x = s.particles.get<Field::Position>();
  for (int j = 0; j < s.particles.real_count(); ++j) v[j] = g * x[j];
  evaluate_kernels(s);
  velocity_gradient(s);
  const auto& l = s.particles.get<Field::VelocityGradient>();
  double worst = 0.0;
  for (int j = 0; j < s.particles.real_count(); ++j) worst = std::max(worst, (l[j] - g).norm());
  EXPECT_LT(worst, 1e-8 * g.norm());

  auto& S = s.particles.get<Field::DeviatoricStress>();
  auto& p = s.particles.get<Field::Pressure>();
  Mat3 dev;
  dev << 4e7, 1e7, -2e7, 1e7, -1e7, 3e6, -2e7, 3e6, -3e7;
  for (int j = 0; j < s.particles.real_count(); ++j) {
    S[j] = dev;
    p[j] = 5e7;
    v[j].setZero();
  }
  s.options.artificial_stress.epsilon = 0.0;
  compute_forces(s);
  const auto& a = s.particles.get<Field::Acceleration>();
  const double margin = 2.0 * 1.3 * dx * 1.01, scale = 1e8 / (2700 * 1.3 * dx);
  double interior = 0.0;
  for (int j = 0; j < s.particles.real_count(); ++j)
    if ((x[j].array() > margin).all() && (x[j].array() < 10 * dx - margin).all())
      interior = std::max(interior, a[j].norm());
  EXPECT_LT(interior, 1e-10 * scale);
}

TEST(Mechanics3D, TranslatingBlockStaysStressFree) {
  MechanicsState<3> s = block(8, 1e-4, false);
  auto& v = s.particles.get<Field::Velocity>();
  for (auto& vj : v) vj = Vec<3>(3.0, -2.0, 1.0);
  auto plan = build_mechanics_plan(s);
  initialise_mechanics(s);
  for (int i = 0; i < 20; ++i)
    for (auto& st : plan) st.run(s);
  double worst = 0.0;
  for (const auto& S : s.particles.get<Field::DeviatoricStress>()) worst = std::max(worst, S.norm());
  EXPECT_LT(worst, 1e-3);  // Pa: rigid translation has no strain rate (round-off only)
  EXPECT_NEAR(s.particles.get<Field::Position>()[0][0] - s.particles.get<Field::ReferencePosition>()[0][0],
              3.0 * s.time, 1e-12);
}
