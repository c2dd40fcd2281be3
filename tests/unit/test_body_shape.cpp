// Outline shape measures (mechanics/body_shape.hpp): exact on the undeformed lattice,
// affine stretches read back, and one stray particle moves the extreme-particle
// measure by its displacement but leaves the outline measure alone.
#include <gtest/gtest.h>

#include "mechanics/body_shape.hpp"
#include "test_support.hpp"

namespace thermosph {
namespace {

using testing::Simulation;

// A 10 mm x 2 mm bar (spacing 0.2 mm at resolution 1) moving in -x: the impact face is x = 0.
Simulation bar(double resolution) {
  return Simulation(testing::elastic_bar_on_wall(-50.0, "[sph]\nresolution = " + std::to_string(resolution) + "\n",
                                                 /*wall=*/false));
}

TEST(BodyShape, UndeformedLatticeIsMeasuredAtItsSize) {
  for (double resolution : {0.5, 1.0, 2.0}) {
    Simulation sim = bar(resolution);
    const BodyShape s = measure_body(sim.state, 0);
    EXPECT_NEAR(s.length, 0.010, 1e-12);
    EXPECT_NEAR(s.face_width, 0.002, 1e-12);
    // Length: phi = 1/2 half a spacing outside the end rows (measured: 1.6e-4 / 0.8e-4 /
    // 0.4e-4 relative at 0.5 / 1 / 2 for bar_wall's 25 mm bar, first order in h).
    EXPECT_NEAR(s.outline_length, 0.010, 1e-4 * 0.010 / resolution) << resolution;
    // Face width (measured: 7e-4 relative at 0.5, where the bar is 5 particles wide and the
    // two sides' kernels overlap on the face row; 6e-9 at 1 and 2).
    EXPECT_NEAR(s.outline_face_width, 0.002, (resolution < 1.0 ? 1e-3 : 1e-6) * 0.002) << resolution;
  }
}

TEST(BodyShape, AffineStretchIsReadBack) {
  // x -> (1.1 x, 0.9 y) about the bar's centre, densities scaled to keep the mass: the
  // outline follows the material, within a fraction of the (stretched) spacing.
  Simulation sim = bar(1.0);
  auto& x = sim.state.particles.get<Field::Position>();
  auto& rho = sim.state.particles.get<Field::Density>();
  const Vec<2> centre(0.005, 0.0);
  for (int j = 0; j < sim.state.particles.real_count(); ++j) {
    const Vec<2> d = x[j] - centre;
    x[j] = centre + Vec<2>(1.1 * d[0], 0.9 * d[1]);
    rho[j] /= 1.1 * 0.9;
  }
  const BodyShape s = measure_body(sim.state, 0);
  const double dp = 0.0002;
  EXPECT_NEAR(s.outline_length, 0.011, 0.05 * dp);
  EXPECT_NEAR(s.outline_face_width, 0.0018, 0.05 * dp);
}

TEST(BodyShape, OneStrayParticleMovesOnlyTheExtremeMeasure) {
  Simulation sim = bar(1.0);
  const double dp = 0.0002;
  const BodyShape before = measure_body(sim.state, 0);
  // Fling the face-corner particle 3 spacings off the face and 3 off the side.
  auto& x = sim.state.particles.get<Field::Position>();
  int corner = 0;
  for (int j = 0; j < sim.state.particles.real_count(); ++j)
    if (x[j][0] - x[j][1] < x[corner][0] - x[corner][1]) corner = j;  // smallest x, largest y
  x[corner] += Vec<2>(-3.0 * dp, 3.0 * dp);
  const BodyShape after = measure_body(sim.state, 0);
  // The extreme measure follows the stray particle: the length grows by its 3 spacings,
  // and the "face" becomes that particle alone (width one spacing instead of ten).
  EXPECT_GT(after.length - before.length, 2.9 * dp);
  EXPECT_GT(before.face_width - after.face_width, 8.9 * dp);
  // The outline loses at most the corner particle's own extent (its material is gone
  // from the corner; measured 0.7 dp on the face row, 0 on the axis), never follows it.
  EXPECT_LT(std::abs(after.outline_length - before.outline_length), 0.05 * dp);
  EXPECT_LT(std::abs(after.outline_face_width - before.outline_face_width), 1.0 * dp);
}

}  // namespace
}  // namespace thermosph

namespace thermosph {
namespace {

TEST(BodyShape, AnnulusBodyHasItsParticlesAndTheOutlineItsOuterDiameter) {
  // A ring (r 3-4 mm) cut from a 8 x 8 mm lattice of 0.25 mm: the lattice points kept are
  // those within the annulus, their count near the annulus area / dp^2. The outline's
  // crossings are the outermost along the line through the centroid (which sits in the
  // hole): a hole or a void inside a body does not cut it, so the length is the outer
  // diameter.
  Simulation sim(R"([scene]
end_time = 1e-6
[[body]]
name = "ring"
material = "al"
min = [-0.004, -0.004]
size = [0.008, 0.008]
cells = [32, 32]
annulus = [0.003, 0.004]
velocity = [10.0, 0.0]
)" + testing::elastic_material());
  const int n = sim.state.particles.real_count();
  const double area = M_PI * (0.004 * 0.004 - 0.003 * 0.003) / (0.00025 * 0.00025);
  EXPECT_NEAR(n, area, 0.05 * area);  // measured 364 vs 351.9: the lattice error of two rims (Gauss circle)
  EXPECT_EQ(sim.state.bodies[0].particle_count, n);
  const auto& x = sim.state.particles.get<Field::Position>();
  for (int j = 0; j < n; ++j) {
    EXPECT_GE(x[j].norm(), 0.003 - 1e-12);
    EXPECT_LE(x[j].norm(), 0.004 + 1e-12);
  }
  const BodyShape s = measure_body(sim.state, 0);
  EXPECT_NEAR(s.outline_length, 0.008, 0.002 * 0.008);  // measured 8.0005 mm
  EXPECT_GT(s.outline_face_width, 0.0);
}

TEST(BodyShape, SymmetryPlanesAreMirroredUnlessTheBodyLiesBetweenTwoParallelOnes) {
  // A 3D block 4 x 2 x 1 mm (0.25 mm spacing) moving in -x, its y = 0 face on a symmetry
  // plane, held between two more at z = 0 and z = 1 mm: across y the whole body is its
  // mirrored double (4 mm wide); across z it is an endless slab, measured as modelled.
  const std::string scene =
      "[scene]\ngeometry = \"3d\"\nend_time = 1e-6\n[[body]]\nname = \"block\"\nmaterial = \"al\"\n"
      "min = [0.0, 0.0, 0.0]\nsize = [0.004, 0.002, 0.001]\ncells = [16, 8, 4]\nvelocity = [-10.0, 0.0, 0.0]\n" +
      testing::symmetry_wall("[0.0, 0.0, 0.0]", "[0.0, 1.0, 0.0]") +
      testing::symmetry_wall("[0.0, 0.0, 0.0]", "[0.0, 0.0, 1.0]") +
      testing::symmetry_wall("[0.0, 0.0, 0.001]", "[0.0, 0.0, -1.0]") + testing::elastic_material();
  testing::Simulation3 sim(scene);
  const BodyShape s = measure_body(sim.state, 0);
  ASSERT_EQ(s.face_widths.size(), 2u);
  EXPECT_NEAR(s.length, 0.004, 1e-12);
  EXPECT_NEAR(s.face_widths[0], 0.004, 1e-12);  // y: mirrored
  EXPECT_NEAR(s.face_widths[1], 0.001, 1e-12);  // z: between parallel planes, as modelled
  EXPECT_NEAR(s.outline_face_widths[0], 0.004, 1e-3 * 0.004);
}

TEST(BodyShape, ASymmetryPlaneAcrossTheImpactAxisHoldsTheFaceAndIsNotMirrored) {
  // The 10 x 2 mm bar moving in -x with its impact face x = 0 on a symmetry plane (the
  // half of two bars meeting head-on): the face is the bar's own, 2 mm wide, and the
  // length its own 10 mm; mirrored, the 20 mm double's leading face would be the image's
  // rear face (the bug: a two_bars half read its rear face, 10.00 mm).
  testing::Simulation sim(testing::elastic_bar_on_wall(-50.0, testing::symmetry_wall("[0.0, 0.0]", "[1.0, 0.0]"),
                                                       /*wall=*/false));
  auto& x = sim.state.particles.get<Field::Position>();
  auto& rho = sim.state.particles.get<Field::Density>();
  for (int j = 0; j < sim.state.particles.real_count(); ++j) {  // widen the face: y *= 1 + 0.5 (1 - x / 10 mm)
    const double stretch = 1.0 + 0.5 * (1.0 - x[j][0] / 0.010);
    x[j][1] *= stretch;
    rho[j] /= stretch;  // the mass stays: the volume fraction inside stays 1
  }
  const BodyShape s = measure_body(sim.state, 0);
  const double face_row = 1.0 + 0.5 * (1.0 - 0.0001 / 0.010);  // the first row, x = 0.1 mm
  EXPECT_NEAR(s.length, 0.010, 1e-12);
  EXPECT_NEAR(s.face_width, (0.002 - 0.0002) * face_row + 0.0002, 1e-3 * 0.002);
  EXPECT_GT(s.outline_face_width, 0.0025);  // the wide face (2.99 mm at x = 0.1 mm), not the 2 mm rear
  EXPECT_NEAR(s.outline_length, 0.010, 2e-3 * 0.010);
}

}  // namespace
}  // namespace thermosph
