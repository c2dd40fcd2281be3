// Scene errors name file, line, key and the accepted range; --set overrides work.
#include <gtest/gtest.h>

#include "io/scene.hpp"
#include "sph/errors.hpp"

using namespace thermosph;

namespace {

const std::string good = R"([scene]
name = "t"
end_time = 1e-6

[[material]]
name = "al"
density = 2700.0
youngs_modulus = 68.9e9
poisson_ratio = 0.33
yield_stress = 0.117e9
tangent_modulus = 0.0068e9

[[body]]
name = "bar"
material = "al"
min = [0.0, 0.0]
size = [0.01, 0.002]
cells = [20, 4]
velocity = [-10.0, 0.0]
)";

// Parse `text`; expect a ConfigError at `line` about `key`, whose message contains `needle`.
void expect_error(const std::string& text, int line, const std::string& key, const std::string& needle,
                  const std::vector<std::string>& overrides = {}) {
  try {
    parse_scene(text, "case.toml", overrides);
    ADD_FAILURE() << "no error; expected one about " << key;
  } catch (const ConfigError& e) {
    if (overrides.empty()) {
      EXPECT_EQ(e.file(), "case.toml");
    }
    if (line >= 0) {
      EXPECT_EQ(e.line(), line) << e.what();
    }
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

// The good scene's bar stood on the axis, (r, z), 8 x 40, flying at 100 m/s onto an anvil.
std::string rz_bar_on_anvil() {
  return replace(replace(replace(replace(good, "name = \"t\"", "name = \"rz\"\ngeometry = \"axisymmetric\""),
                                 "size = [0.01, 0.002]", "size = [0.002, 0.01]"),
                         "cells = [20, 4]", "cells = [8, 40]"),
                 "velocity = [-10.0, 0.0]", "velocity = [0.0, -100.0]") +
         "\n[[wall]]\nname = \"anvil\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n";
}

}  // namespace

TEST(SceneParser, ReadsAGoodScene) {
  const Scene s = parse_scene(good, "case.toml");
  ASSERT_EQ(s.bodies.size(), 1u);
  EXPECT_EQ(s.bodies[0].cells[0], 20);
  EXPECT_DOUBLE_EQ(s.materials[0].youngs_modulus, 68.9e9);
  EXPECT_DOUBLE_EQ(s.mechanics.viscosity.alpha, 1.0);  // default
  EXPECT_EQ(s.mechanics.kernel, KernelKind::CubicSpline);
}

TEST(SceneParser, SyntaxErrorHasFileAndLine) {
  expect_error(replace(good, "density = 2700.0", "density = = 2700.0"), 7, "(syntax)", "case.toml:7");
}

TEST(SceneParser, UnknownKeyIsAnError) {
  expect_error(replace(good, "density = 2700.0", "density = 2700.0\ndensty = 1.0"), 8, "material.0.densty",
               "unknown key");
}

TEST(SceneParser, WrongType) {
  expect_error(replace(good, "youngs_modulus = 68.9e9", "youngs_modulus = \"stiff\""), 8, "material.0.youngs_modulus",
               "expected a number");
}

TEST(SceneParser, NonPhysicalMaterialValues) {
  expect_error(replace(good, "density = 2700.0", "density = -1.0"), 7, "material.0.density", "density > 0");
  expect_error(replace(good, "poisson_ratio = 0.33", "poisson_ratio = 0.5"), 9, "material.0.poisson_ratio", "nu < 0.5");
  expect_error(replace(good, "tangent_modulus = 0.0068e9", "tangent_modulus = 70e9"), 11, "material.0.tangent_modulus",
               "E_T < E");
}

TEST(SceneParser, ZeroParticles) {
  expect_error(replace(good, "cells = [20, 4]", "cells = [20, 0]"), 18, "body.0.cells", "zero particles");
}

TEST(SceneParser, OverlappingBodies) {
  const std::string two = good + R"(
[[body]]
name = "second"
material = "al"
min = [0.005, 0.001]
size = [0.01, 0.002]
cells = [20, 4]
)";
  expect_error(two, 21, "body.1.min", "overlaps body 'bar'");
}

TEST(SceneParser, UnknownKernelListsTheChoices) {
  expect_error(good + "\n[sph]\nkernel = \"cubic\"\n", 22, "sph.kernel", "wendland_c2");
}

TEST(SceneParser, ViscositySwitchKeysAreReadAndChecked) {
  // Defaults (issue 8): the constant viscosity (the switch diverged under refinement in the
  // seed cases), the switch's floor 0.2 when it is chosen, and the artificial stress only on
  // pairs closer than the spacing.
  const Scene c = parse_scene(good, "case.toml");
  EXPECT_EQ(c.mechanics.viscosity.switch_kind, ViscositySwitch::Constant);
  EXPECT_EQ(c.mechanics.artificial_stress.onset, ArtificialStressOnset::Closer);
  const Scene sw =
      parse_scene(good + "\n[mechanics.artificial_viscosity]\nswitch = \"morris_monaghan\"\n", "case.toml");
  EXPECT_DOUBLE_EQ(sw.mechanics.viscosity.alpha_min, 0.2);
  const Scene low = parse_scene(
      good + "\n[mechanics.artificial_viscosity]\nswitch = \"morris_monaghan\"\nalpha = 0.15\n", "case.toml");
  EXPECT_DOUBLE_EQ(low.mechanics.viscosity.alpha_min, 0.15);  // the floor never above the ceiling
  const Scene classic = parse_scene(good +
                                        "\n[mechanics.artificial_viscosity]\nswitch = \"constant\"\n"
                                        "[mechanics.artificial_stress]\nonset = \"spacing\"\n",
                                    "case.toml");
  EXPECT_EQ(classic.mechanics.viscosity.switch_kind, ViscositySwitch::Constant);
  EXPECT_EQ(classic.mechanics.artificial_stress.onset, ArtificialStressOnset::Spacing);
  expect_error(good + "\n[mechanics.artificial_stress]\nonset = \"near\"\n", 22, "mechanics.artificial_stress.onset",
               "closer");
  const Scene m = parse_scene(good +
                                  "\n[mechanics.artificial_viscosity]\nswitch = \"morris_monaghan\"\n"
                                  "alpha_min = 0.1\ndecay = 0.1\nbalsara = true\n",
                              "case.toml");
  EXPECT_EQ(m.mechanics.viscosity.switch_kind, ViscositySwitch::MorrisMonaghan);
  EXPECT_DOUBLE_EQ(m.mechanics.viscosity.alpha_min, 0.1);
  EXPECT_DOUBLE_EQ(m.mechanics.viscosity.decay, 0.1);
  EXPECT_TRUE(m.mechanics.viscosity.balsara);
  const std::string table = good + "\n[mechanics.artificial_viscosity]\n";
  expect_error(table + "switch = \"cullen\"\n", 22, "mechanics.artificial_viscosity.switch", "morris_monaghan");
  expect_error(table + "switch = \"morris_monaghan\"\nalpha = 0.0\n", 23, "mechanics.artificial_viscosity.alpha",
               "ceiling");
  expect_error(table + "switch = \"morris_monaghan\"\nalpha = 0.5\nalpha_min = 0.6\n", 24,
               "mechanics.artificial_viscosity.alpha_min", "alpha_min <= alpha");
  expect_error(good, -1, "mechanics.max_energy_drift", "fraction of the initial energy",
               {"mechanics.max_energy_drift=0"});
  // The switch without a floor next to the artificial stress (the default epsilon 0.3) is refused.
  expect_error(table + "switch = \"morris_monaghan\"\nalpha_min = 0.0\n", 23,
               "mechanics.artificial_viscosity.alpha_min", "alpha_min > 0 with the switch");
  EXPECT_NO_THROW(
      parse_scene(table + "switch = \"morris_monaghan\"\n[mechanics.artificial_stress]\nepsilon = 0.0\n", "case.toml"));
  // Switch keys without the switch have no effect: refused.
  expect_error(table + "switch = \"constant\"\nalpha_min = 0.1\n", 23, "mechanics.artificial_viscosity.alpha_min",
               "not used");
}

TEST(SceneParser, AnnulusBodiesAreChecked) {
  const std::string ring = replace(good, "cells = [20, 4]", "cells = [20, 4]\nannulus = [0.0005, 0.001]");
  EXPECT_DOUBLE_EQ(parse_scene(ring, "case.toml").bodies[0].annulus[1], 0.001);
  expect_error(replace(good, "cells = [20, 4]", "cells = [20, 4]\nannulus = [0.001, 0.0005]"), 19, "body.0.annulus",
               "r_in < r_out");
  expect_error(replace(good, "cells = [20, 4]", "cells = [20, 4]\nannulus = [0.0005, 0.002]"), 19, "body.0.annulus",
               "half the box's smaller side");
}

TEST(SceneParser, OverridesReplaceAndAreChecked) {
  const Scene s =
      parse_scene(good, "case.toml", {"scene.end_time=2e-6", "sph.kernel=wendland_c4", "body.0.cells=[40, 8]"});
  EXPECT_DOUBLE_EQ(s.end_time, 2e-6);
  EXPECT_EQ(s.mechanics.kernel, KernelKind::WendlandC4);
  EXPECT_EQ(s.bodies[0].cells[1], 8);
  expect_error(good, -1, "material.0.poisson_ratio", "--set", {"material.0.poisson_ratio=0.7"});
  expect_error(good, -1, "scene.end_tme", "unknown key", {"scene.end_tme=1"});
}

TEST(SceneParser, ResolutionScalesCells) {
  const Scene s = parse_scene(good, "case.toml", {"sph.resolution=2"});
  EXPECT_EQ(s.bodies[0].cells[0], 40);
  EXPECT_EQ(s.bodies[0].cells[1], 8);
}

namespace {
// A thermal-only plate of `cells` x `cells` particles; `thermal` is the [thermal] table's body.
std::string heat_scene(int cells, const std::string& thermal = "") {
  return R"([scene]
name = "h"
physics = "thermal"
end_time = 1.0

[thermal]
)" + thermal +
         R"(

[[material]]
name = "steel"
density = 7850.0
conductivity = 45.0
specific_heat = 490.0

[[body]]
name = "plate"
material = "steel"
min = [0.0, 0.0]
size = [0.1, 0.1]
cells = [)" +
         std::to_string(cells) + ", " + std::to_string(cells) + R"(]
temperature = 300.0
)";
}
}  // namespace

TEST(SceneParser, AutomaticHeatSolverFollowsTheMeasuredCrossovers) {
  // Below 30 000 unknowns (2D) Jacobi-PCG, above it AMG-PCG; never left unresolved.
  const Scene small = parse_scene(heat_scene(100), "h.toml");
  EXPECT_EQ(small.thermal.solver.kind, HeatSolverKind::CvodePcg);
  EXPECT_EQ(small.thermal.solver.preconditioner, HeatPreconditioner::Jacobi);
  EXPECT_NE(small.thermal.solver_reason.find("auto: 10000 unknowns < 30000"), std::string::npos)
      << small.thermal.solver_reason;
  const Scene large = parse_scene(heat_scene(200), "h.toml");
  EXPECT_EQ(large.thermal.solver.kind, HeatSolverKind::CvodePcg);
  EXPECT_EQ(large.thermal.solver.preconditioner, HeatPreconditioner::Amg);
  // A named solver is kept as named, with its preconditioner.
  const Scene named = parse_scene(heat_scene(200, "solver = \"cvode_cholmod\""), "h.toml");
  EXPECT_EQ(named.thermal.solver.kind, HeatSolverKind::CvodeCholmod);
  EXPECT_EQ(named.thermal.solver_reason, "chosen in the scene");
  const Scene amg = parse_scene(heat_scene(10, "solver = \"cvode_pcg\"\npreconditioner = \"amg\""), "h.toml");
  EXPECT_EQ(amg.thermal.solver.preconditioner, HeatPreconditioner::Amg);
  // Coupled runs restart CVODE each interval: Jacobi at any size; 3D: Jacobi to 200k.
  HeatSolverOptions a;
  a.kind = HeatSolverKind::Auto;
  EXPECT_EQ(resolve_heat_solver(a, {500000, 2, true}).options.preconditioner, HeatPreconditioner::Jacobi);
  EXPECT_EQ(resolve_heat_solver(a, {100000, 3, false}).options.preconditioner, HeatPreconditioner::Jacobi);
  EXPECT_EQ(resolve_heat_solver(a, {300000, 3, false}).options.preconditioner, HeatPreconditioner::Amg);
  // Fixed-temperature particles make the operator unsymmetric: auto takes GMRES, and
  // the solvers that need symmetry are refused by name.
  const std::string fixed =
      "\n[[thermal_bc]]\nkind = \"fixed\"\ntemperature = 300.0\nmin = [0.0, 0.0]\nmax = [0.01, 0.1]\n";
  const Scene held = parse_scene(heat_scene(200) + fixed, "h.toml");
  EXPECT_EQ(held.thermal.solver.kind, HeatSolverKind::CvodeSpgmr);
  expect_error(heat_scene(10, "solver = \"cvode_pcg\"") + fixed, -1, "thermal.solver", "unsymmetric");
  expect_error(heat_scene(10, "solver = \"cvode_cholmod\"") + fixed, -1, "thermal.solver", "unsymmetric");
  // A preconditioner without a solver would be silently overridden by the choice: refused.
  expect_error(heat_scene(10, "preconditioner = \"amg\""), -1, "thermal.preconditioner", "automatic solver choice");
}

TEST(SceneParser, AxisymmetricScenesNameWhatTheyRefuse) {
  const std::string axi = replace(good, "name = \"t\"", "name = \"t\"\ngeometry = \"axisymmetric\"");
  EXPECT_EQ(parse_scene(axi, "case.toml").mechanics.geometry, Geometry::Axisymmetric);
  expect_error(replace(good, "name = \"t\"", "name = \"t\"\ngeometry = \"spherical\""), 3, "scene.geometry",
               "expected one of: plane_strain, axisymmetric, 3d");
  // A thermal-only (r, z) scene: its axis an insulated mirror the reader adds; mirror
  // walls are planes z = const (or the axis, insulated); anything else would be a cone.
  const std::string heat_axi =
      replace(heat_scene(10), "physics = \"thermal\"", "physics = \"thermal\"\ngeometry = \"axisymmetric\"");
  const Scene ht = parse_scene(heat_axi, "h.toml");
  ASSERT_EQ(ht.thermal_bcs.size(), 1u);
  EXPECT_EQ(ht.thermal_bcs[0].kind, ThermalBcSpec::Kind::Insulated);
  EXPECT_DOUBLE_EQ(ht.thermal_bcs[0].normal[0], 1.0);
  const std::string wall = "[[thermal_bc]]\nkind = \"insulated\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n";
  EXPECT_EQ(parse_scene(heat_axi + wall, "h.toml").thermal_bcs.size(), 1u);  // the axis, once
  expect_error(heat_axi + replace(replace(wall, "insulated", "dirichlet"), "normal", "temperature = 300.0\nnormal"), -1,
               "thermal_bc.0.kind", "insulated by symmetry");
  expect_error(heat_axi + replace(wall, "[1.0, 0.0]", "[1.0, 1.0]"), -1, "thermal_bc.0.normal", "cone");
  // Revolved into 3D: a cylinder, no axis wall (there is no axis plane in 3D).
  const Scene h3 = parse_scene(heat_axi, "h.toml", {"scene.geometry=3d"});
  EXPECT_TRUE(h3.revolved);
  EXPECT_EQ(h3.bodies[0].shape, BodySpec::Shape::Cylinder);
  EXPECT_TRUE(h3.thermal_bcs.empty());
  expect_error(replace(axi, "min = [0.0, 0.0]", "min = [-0.001, 0.0]"), 17, "body.0.min", "r = x >= 0");
  expect_error(axi + "[[wall]]\nkind = \"ghost\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n", 22, "wall.0.kind",
               "must be kind = \"symmetry\"");
  expect_error(axi + "[[wall]]\nkind = \"repulsive\"\npoint = [0.0, -0.001]\nnormal = [0.0, 1.0]\n", 22, "wall.0.kind",
               "ghost, kinematic or symmetry walls");
  // The axis is added as a symmetry plane unless the scene has one.
  const Scene s = parse_scene(axi, "case.toml");
  ASSERT_EQ(s.walls.size(), 1u);
  EXPECT_TRUE(s.walls[0].symmetry);
  const Scene t =
      parse_scene(axi + "[[wall]]\nkind = \"symmetry\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n", "case.toml");
  EXPECT_EQ(t.walls.size(), 1u);
}

TEST(SceneParser, ArtificialStressAutoFollowsTheGeometry) {
  // Unset or "auto": off in (r, z) (rings: no particles around the hoop), 0.3 in plane
  // strain and 3D; a number is kept as given; any other word is refused.
  const std::string axi = replace(good, "name = \"t\"", "name = \"t\"\ngeometry = \"axisymmetric\"");
  EXPECT_DOUBLE_EQ(parse_scene(good, "case.toml").mechanics.artificial_stress.epsilon, 0.3);
  EXPECT_DOUBLE_EQ(parse_scene(axi, "case.toml").mechanics.artificial_stress.epsilon, 0.0);
  const Scene revolved = parse_scene(axi, "case.toml", {"scene.geometry=3d", "body.0.velocity=[0.0, -10.0]"});
  EXPECT_DOUBLE_EQ(revolved.mechanics.artificial_stress.epsilon, 0.3);
  EXPECT_NE(revolved.mechanics.artificial_stress.reason.find("auto"), std::string::npos);
  const std::string named = "\n[mechanics.artificial_stress]\nepsilon = ";
  EXPECT_DOUBLE_EQ(parse_scene(axi + named + "0.2\n", "case.toml").mechanics.artificial_stress.epsilon, 0.2);
  EXPECT_DOUBLE_EQ(parse_scene(axi + named + "\"auto\"\n", "case.toml").mechanics.artificial_stress.epsilon, 0.0);
  expect_error(axi + named + "\"on\"\n", -1, "mechanics.artificial_stress.epsilon", "or \"auto\"");
}

TEST(SceneParser, ThreeDScenesReadBoxesCylindersAndRevolvedBars) {
  const std::string three = replace(good, "name = \"t\"", "name = \"t\"\ngeometry = \"3d\"");
  // A box in x, y, z.
  const std::string box = replace(replace(replace(replace(three, "min = [0.0, 0.0]", "min = [0.0, 0.0, 0.0]"),
                                                  "size = [0.01, 0.002]", "size = [0.01, 0.002, 0.003]"),
                                          "cells = [20, 4]", "cells = [20, 4, 6]"),
                                  "velocity = [-10.0, 0.0]", "velocity = [-10.0, 0.0, 1.0]");
  const Scene b = parse_scene(box, "case.toml");
  EXPECT_EQ(b.dimension, 3);
  EXPECT_EQ(b.mechanics.geometry, Geometry::ThreeD);
  EXPECT_FALSE(b.revolved);
  EXPECT_EQ(b.bodies[0].particle_count(), 20 * 4 * 6);
  EXPECT_DOUBLE_EQ(b.bodies[0].velocity[2], 1.0);
  EXPECT_DOUBLE_EQ(b.bodies[0].spacing()[2], 0.0005);
  // scene.dimension = 3 is the same; a contradiction is refused.
  EXPECT_EQ(parse_scene(replace(box, "geometry = \"3d\"", "dimension = 3"), "case.toml").mechanics.geometry,
            Geometry::ThreeD);
  expect_error(replace(box, "geometry = \"3d\"", "geometry = \"3d\"\ndimension = 2"), 4, "scene.dimension",
               "contradicts scene.geometry");
  // Every vector has three components; two are refused with a hint.
  expect_error(replace(box, "velocity = [-10.0, 0.0, 1.0]", "velocity = [-10.0, 0.0]"), 20, "body.0.velocity",
               "expected an array of 3 numbers");
  expect_error(replace(box, "cells = [20, 4, 6]", "cells = [20, 4, 0]"), 19, "body.0.cells", "zero particles");
  expect_error(replace(box, "cells = [20, 4, 6]", "cells = [20, 4, 6]\nannulus = [0.0, 0.001]"), 20, "body.0.annulus",
               "not for 3D");

  // A cylinder: its axis normalised, a cubic lattice across and along, the points within
  // its radius kept (their count near pi (n/2)^2 per layer), its bounding box.
  const std::string cyl_body = R"([[body]]
name = "rod"
material = "al"
shape = "cylinder"
base = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 2.0]
length = 0.01
radius = 0.002
cells = [16, 40]
velocity = [0.0, 0.0, -100.0]
)";
  const std::string cyl = three.substr(0, three.find("[[body]]")) + cyl_body;
  const Scene c = parse_scene(cyl, "case.toml");
  const BodySpec& rod = c.bodies[0];
  EXPECT_EQ(rod.shape, BodySpec::Shape::Cylinder);
  EXPECT_DOUBLE_EQ(rod.axis[2], 1.0);
  EXPECT_EQ(rod.cells[0], 16);
  EXPECT_EQ(rod.cells[2], 40);
  EXPECT_EQ(rod.particle_count(), 208 * 40);  // 208 of the 16 x 16 cell centres lie within r = 8 cells
  EXPECT_NEAR(rod.min[0], -0.002, 1e-15);
  EXPECT_NEAR(rod.size[2], 0.01, 1e-15);
  for (int iz : {0, 39})
    for (int i = 0; i < 16; ++i) {
      const auto x = rod.lattice_point(i, 7, iz);
      // Kept exactly when within the radius of the z axis (computed here, not by the body).
      EXPECT_EQ(rod.keeps(x), std::hypot(x[0], x[1]) <= 0.002) << x[0] << ", " << x[1];
      // The frame across a z axis: e1 = y, e2 = z x y = -x.
      EXPECT_NEAR(x[1], (i + 0.5) * 0.00025 - 0.002, 1e-15);
      EXPECT_NEAR(x[0], 0.002 - 7.5 * 0.00025, 1e-15);
      EXPECT_GT(x[2], 0.0);
      EXPECT_LT(x[2], 0.01);
    }
  // A second rod beside it (touching) is accepted; one pushed into it overlaps.
  const std::string second = replace(replace(cyl_body, "name = \"rod\"", "name = \"rod2\""), "base = [0.0, 0.0, 0.0]",
                                     "base = [0.004, 0.0, 0.0]");
  EXPECT_EQ(parse_scene(cyl + second, "case.toml").bodies.size(), 2u);
  expect_error(cyl + replace(second, "base = [0.004, 0.0, 0.0]", "base = [0.003, 0.0, 0.001]"), 24, "body.1.min",
               "overlaps body 'rod'");
  expect_error(replace(cyl, "axis = [0.0, 0.0, 2.0]", "axis = [0.0, 0.0, 0.0]"), 19, "body.0.axis", "non-zero");
  expect_error(replace(cyl, "length = 0.01", "length = 0.01\ninner_radius = 0.002"), 21, "body.0.inner_radius",
               "expected < radius");
  expect_error(replace(good, "name = \"bar\"", "name = \"bar\"\nshape = \"cylinder\""), 15, "body.0.shape",
               "for 3D scenes");

  // A scene written in (r, z) and run as 3D: its bar revolves to a cylinder about y with
  // the same spacing, its axis wall is no wall in 3D, its probes keep (r, z) as (x, y).
  const std::string rz = rz_bar_on_anvil() + "\n[[probe]]\nname = \"face\"\nbody = \"bar\"\nposition = [0.0, 0.0]\n";
  const Scene a = parse_scene(rz, "case.toml");
  EXPECT_EQ(a.walls.size(), 2u);  // the anvil and the axis
  const Scene r = parse_scene(rz, "case.toml", {"scene.geometry=3d"});
  EXPECT_TRUE(r.revolved);
  EXPECT_EQ(r.dimension, 3);
  ASSERT_EQ(r.walls.size(), 1u);
  EXPECT_EQ(r.walls[0].normal, Vec<3>(0.0, 1.0, 0.0));
  const BodySpec& bar = r.bodies[0];
  EXPECT_EQ(bar.shape, BodySpec::Shape::Cylinder);
  EXPECT_EQ(bar.cells[0], 16);
  EXPECT_EQ(bar.cells[2], 40);
  EXPECT_DOUBLE_EQ(bar.axis[1], 1.0);
  EXPECT_DOUBLE_EQ(bar.spacing()[0], a.bodies[0].spacing()[0]);
  EXPECT_DOUBLE_EQ(bar.velocity[1], -100.0);
  EXPECT_EQ(bar.particle_count(), 208 * 40);
  // The lattice across is the axisymmetric one mirrored: x = (i + 1/2) dr, |z| = dr/2 nearest.
  EXPECT_NEAR(bar.lattice_point(8, 8, 0)[0], 0.000125, 1e-15);
  EXPECT_NEAR(bar.lattice_point(8, 8, 0)[1], 0.000125, 1e-15);
  // Two revolved bars sharing volume are refused (checked on the cylinders).
  const std::string second_bar =
      "\n[[body]]\nname = \"bar2\"\nmaterial = \"al\"\nmin = [0.0, 0.009]\nsize = [0.002, 0.01]\ncells = [8, 40]\n";
  expect_error(rz + second_bar, -1, "body.1.min", "overlaps body 'bar'", {"scene.geometry=3d"});
  EXPECT_EQ(parse_scene(replace(rz + second_bar, "min = [0.0, 0.009]", "min = [0.0, 0.011]"), "case.toml",
                        {"scene.geometry=3d"})
                .bodies.size(),
            2u);
  // What does not revolve is refused.
  expect_error(rz, -1, "body.0.velocity", "move along the axis only",
               {"scene.geometry=3d", "body.0.velocity=[1.0, -100.0]"});
  expect_error(rz + "\n[[wall]]\npoint = [0.004, 0.0]\nnormal = [-1.0, 0.0]\n", 34, "wall.1.normal",
               "revolve to a cone", {"scene.geometry=3d"});
  expect_error(replace(rz, "[[probe]]",
                       "[[initial_temperature]]\ncenter = [0.001, 0.005]\nradius = 0.001\n"
                       "temperature = 400.0\n\n[[probe]]"),
               -1, "initial_temperature.0.center", "torus",
               {"scene.geometry=3d", "scene.physics=\"thermomechanical\"", "material.0.conductivity=200.0",
                "material.0.specific_heat=900.0"});
}

TEST(SceneParser, SymmetryPlanesCutBodiesThroughTheirOwnSymmetryPlanes) {
  // A revolved bar built as a half or a quarter: symmetry planes through its axis, and
  // the lattice points behind them cut away (the planes' mirror ghosts stand in for them).
  const std::string rz = rz_bar_on_anvil();
  const Scene full = parse_scene(rz, "case.toml", {"scene.geometry=3d"});
  const Scene half = parse_scene(rz, "case.toml", {"scene.geometry=3d", "scene.revolve=\"half\""});
  const Scene quarter = parse_scene(rz, "case.toml", {"scene.geometry=3d", "scene.revolve=\"quarter\""});
  EXPECT_EQ(full.revolve, Scene::Revolve::Full);
  EXPECT_EQ(quarter.revolve, Scene::Revolve::Quarter);
  ASSERT_EQ(half.walls.size(), 2u);     // the anvil, z = 0
  ASSERT_EQ(quarter.walls.size(), 3u);  // the anvil, x = 0, z = 0
  for (const auto& w : quarter.walls) EXPECT_EQ(w.symmetry, w.name != "anvil") << w.name;
  EXPECT_EQ(full.bodies[0].particle_count(), 208 * 40);
  EXPECT_EQ(half.bodies[0].particle_count(), 104 * 40);
  EXPECT_EQ(quarter.bodies[0].particle_count(), 52 * 40);
  // Every point kept is x, z > 0; the exact volume is the quarter's.
  quarter.bodies[0].for_each_kept_point([](const std::array<double, 3>& x) {
    EXPECT_GT(x[0], 0.0);
    EXPECT_GT(x[2], 0.0);
    return true;
  });
  EXPECT_DOUBLE_EQ(quarter.bodies[0].volume_ratio(52 * 40, 3), full.bodies[0].volume_ratio(208 * 40, 3));
  expect_error(rz, -1, "scene.revolve", "expected one of: full, half, quarter",
               {"scene.geometry=3d", "scene.revolve=\"third\""});
  expect_error(rz, -1, "scene.revolve", "only a 3D scene written in (r, z)", {"scene.revolve=\"quarter\""});

  // A symmetry wall in a plane-strain scene cuts a box through its centre plane; off the
  // centre, or through a lattice row, or oblique, it is refused by name.
  const std::string box = replace(good, "velocity = [-10.0, 0.0]", "min = [-0.005, 0.0]\nvelocity = [0.0, -10.0]");
  const std::string box_at_origin = replace(box, "min = [0.0, 0.0]\n", "");
  const std::string plane =
      "\n[[wall]]\nname = \"mid\"\nkind = \"symmetry\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n";
  const Scene cut = parse_scene(box_at_origin + plane, "case.toml");
  EXPECT_EQ(cut.bodies[0].particle_count(), 10 * 4);
  ASSERT_EQ(cut.bodies[0].cuts.size(), 1u);
  expect_error(box_at_origin + replace(plane, "point = [0.0, 0.0]", "point = [0.001, 0.0]"), 24, "wall.0.point",
               "through the body's centre");
  expect_error(replace(box_at_origin, "cells = [20, 4]", "cells = [21, 4]") + plane, 24, "wall.0.point",
               "even number of cells");
  expect_error(box_at_origin + replace(plane, "normal = [1.0, 0.0]", "normal = [1.0, 1.0]"), 24, "wall.0.point",
               "normal to one of the body's lattice axes");
}

TEST(SceneParser, RevolvedViewIsForAxisymmetricScenesWithVtkOutput) {
  const std::string rz = rz_bar_on_anvil();
  EXPECT_EQ(parse_scene(rz, "case.toml", {"output.revolved_copies=24"}).output.revolved_copies, 24);
  expect_error(good, -1, "output.revolved_copies", "only an axisymmetric (r, z) scene", {"output.revolved_copies=24"});
  expect_error(rz, -1, "output.revolved_copies", "3D scene is 3D already",
               {"scene.geometry=3d", "output.revolved_copies=24"});
  expect_error(rz, -1, "output.revolved_copies", "output.vtk = false",
               {"output.revolved_copies=24", "output.vtk=false"});
  expect_error(rz, -1, "output.revolved_copies", "3600", {"output.revolved_copies=5000"});
}

TEST(SceneParser, KinematicWallsAreFrictionlessConstraints) {
  const std::string wall = "[[wall]]\nkind = \"kinematic\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n";
  const Scene sc = parse_scene(good + wall, "case.toml");
  ASSERT_EQ(sc.walls.size(), 1u);
  EXPECT_EQ(sc.walls[0].kind, WallKind::Kinematic);
  EXPECT_TRUE(sc.walls[0].slip);
  expect_error(good + wall + "slip = false\n", -1, "wall.0.slip", "frictionless");
  expect_error(good + wall + "strength = 1.0\n", -1, "wall.0.strength", "only a repulsive wall");
  expect_error(good + "[[wall]]\nkind = \"sticky\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n", -1, "wall.0.kind",
               "ghost, repulsive, kinematic, symmetry");
}

TEST(SceneParser, TotalLagrangianRefusesWhatItDoesNotRun) {
  const std::string tl = good + "\n[mechanics]\nformulation = \"total_lagrangian\"\n";  // formulation on line 22
  // Its rigid ghost wall (a unilateral mirror, mechanics/total_lagrangian.hpp) slips by
  // construction; in a coupled scene it is an insulated mirror, as the symmetry planes.
  const std::string ghost = "[[wall]]\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n";
  EXPECT_EQ(parse_scene(tl + ghost, "case.toml").walls.at(0).kind, WallKind::Ghost);
  expect_error(tl + ghost + "slip = false\n", -1, "wall.0.slip", "frictionless");
  // How it lets go: the body at lift-off (the default) or the face column by column.
  EXPECT_FALSE(parse_scene(tl + ghost, "case.toml").walls.at(0).local_release);
  EXPECT_TRUE(parse_scene(tl + ghost + "release = \"local\"\n", "case.toml").walls.at(0).local_release);
  expect_error(tl + ghost + "release = \"sometimes\"\n", -1, "wall.0.release", "body");
  expect_error(good + "[[wall]]\nkind = \"repulsive\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\nrelease = \"local\"\n",
               -1, "wall.0.release", "only a total-Lagrangian ghost wall");
  // The updated-Lagrangian remedies and options it replaces.
  expect_error(tl + "kernel_correction = true\n", 23, "mechanics.kernel_correction",
               "not used by the total-Lagrangian");
  expect_error(tl + "[mechanics.artificial_stress]\nepsilon = 0.3\n", 24, "mechanics.artificial_stress.epsilon",
               "no tensile instability");
  expect_error(tl + "[sph]\nskin = 0.2\n", 24, "sph.skin", "fixed at t = 0");
  // Its hourglass coefficient belongs to it alone.
  expect_error(good + "\n[mechanics]\nhourglass = 1.0\n", 22, "mechanics.hourglass", "total_lagrangian");
  // And what it does accept: a repulsive wall, the hourglass control, the viscosity switch.
  const Scene ok = parse_scene(tl + "hourglass = 0.5\n[mechanics.artificial_viscosity]\nswitch = \"morris_monaghan\"\n"
                                    "[[wall]]\nkind = \"repulsive\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n",
                               "case.toml");
  EXPECT_EQ(ok.mechanics.formulation, Formulation::TotalLagrangian);
  EXPECT_EQ(ok.mechanics.total_lagrangian.hourglass, 0.5);
  EXPECT_EQ(ok.mechanics.artificial_stress.epsilon, 0.0);
}
