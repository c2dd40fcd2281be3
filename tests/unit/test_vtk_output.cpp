// The revolved view of an axisymmetric snapshot: every ring drawn as N points around
// the y axis, its vectors and stress tensors rotated with it (io/vtk_output.hpp).
// Read back through VTK's own reader and checked against the (r, z) snapshot: positions
// on the ring's circle, v . e_r = v_r and v . e_theta = 0, the tensor's components in
// (e_r, e_z, e_theta) the (r, z, theta) ones, its invariants unchanged.
// The index on the caller's schedule (set_index_deferred, flush), and the ranges the writer
// records (given to VTK, not computed by it) against the arrays read back.
#include <gtest/gtest.h>
#include <unistd.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "io/vtk_output.hpp"
#include "test_support.hpp"

using namespace thermosph;
using namespace thermosph::testing;

namespace {

vtkSmartPointer<vtkUnstructuredGrid> read_grid(const std::string& path) {
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkSmartPointer<vtkUnstructuredGrid> grid = reader->GetOutput();
  return grid;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(VtkOutput, RevolvedViewDrawsEachRingAroundTheAxisWithItsVectorsAndTensorsRotated) {
  // A small (r, z) bar with a velocity and a stress that differ in every component.
  Simulation sim(
      "[scene]\ngeometry = \"axisymmetric\"\nend_time = 1e-6\n"
      "[[body]]\nname = \"bar\"\nmaterial = \"al\"\nmin = [0.0, 0.0]\nsize = [0.002, 0.004]\ncells = [4, 8]\n"
      "velocity = [0.0, -10.0]\n" +
      elastic_material());
  auto& p = sim.state.particles;
  const int n = p.real_count();
  auto& x = p.get<Field::Position>();
  auto& v = p.get<Field::Velocity>();
  auto& S = p.get<Field::DeviatoricStress>();
  auto& pr = p.get<Field::Pressure>();
  for (int j = 0; j < n; ++j) {
    v[j] = Vec<2>(3.0 + x[j][0] * 1e3, -10.0 + x[j][1] * 1e3);
    S[j] << 1.0e8, 0.4e8, 0.0, 0.4e8, -0.3e8, 0.0, 0.0, 0.0, -0.7e8;  // (r, z, theta); S_rz = 0.4e8
    pr[j] = 0.2e8 * (j + 1) / n;
  }
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("thermosph_vtk_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int copies = 8;
  {
    VtkSeries series(dir.string(), "particles");
    series.set_revolved_copies(copies);
    series.write(p, 0.0);
    series.write(p, 1e-6);
    EXPECT_EQ(series.revolved_pvd_path(), dir.string() + "/particles_revolved.pvd");
  }
  const std::string index = read_text((dir / "particles_revolved.pvd").string());
  EXPECT_NE(index.find("particles_revolved_00000.vtu"), std::string::npos);
  EXPECT_NE(index.find("particles_revolved_00001.vtu"), std::string::npos);
  auto rz = read_grid((dir / "particles_00001.vtu").string());
  auto rev = read_grid((dir / "particles_revolved_00001.vtu").string());
  ASSERT_EQ(rz->GetNumberOfPoints(), n);
  ASSERT_EQ(rev->GetNumberOfPoints(), static_cast<vtkIdType>(n) * copies);
  vtkDataArray* vel = rev->GetPointData()->GetArray("velocity");
  vtkDataArray* stress = rev->GetPointData()->GetArray("stress");
  vtkDataArray* vm = rev->GetPointData()->GetArray("von_mises_stress");
  vtkDataArray* vm_rz = rz->GetPointData()->GetArray("von_mises_stress");
  vtkDataArray* stress_rz = rz->GetPointData()->GetArray("stress");
  ASSERT_TRUE(vel && stress && vm && vm_rz && stress_rz);
  double worst = 0.0;
  for (int k = 0; k < copies; ++k) {
    const double th = 2.0 * std::numbers::pi * k / copies;
    const double er[3] = {std::cos(th), 0.0, std::sin(th)}, ez[3] = {0.0, 1.0, 0.0},
                 et[3] = {-std::sin(th), 0.0, std::cos(th)};
    const double* axes[3] = {er, ez, et};  // the (r, z, theta) tensor's axes
    for (int j = 0; j < n; ++j) {
      const vtkIdType q = static_cast<vtkIdType>(k) * n + j;
      double X[3], V[3], T[9], T0[9];
      rev->GetPoint(q, X);
      vel->GetTuple(q, V);
      stress->GetTuple(q, T);
      stress_rz->GetTuple(j, T0);
      worst = std::max(worst, std::abs(X[0] * er[0] + X[2] * er[2] - x[j][0]) / 1e-3);  // on the ring's circle
      worst = std::max(worst, std::abs(X[0] * et[0] + X[2] * et[2]) / 1e-3);
      worst = std::max(worst, std::abs(X[1] - x[j][1]) / 1e-3);
      worst = std::max(worst, std::abs(V[0] * er[0] + V[2] * er[2] - v[j][0]) / 10.0);
      worst = std::max(worst, std::abs(V[0] * et[0] + V[2] * et[2]) / 10.0);
      worst = std::max(worst, std::abs(V[1] - v[j][1]) / 10.0);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double e_a_T_e_b = 0.0;
          for (int i = 0; i < 3; ++i)
            for (int l = 0; l < 3; ++l) e_a_T_e_b += axes[a][i] * T[3 * i + l] * axes[b][l];
          worst = std::max(worst, std::abs(e_a_T_e_b - T0[3 * a + b]) / 1e8);
        }
      worst = std::max(worst, std::abs(vm->GetTuple1(q) - vm_rz->GetTuple1(j)) / 1e8);
    }
  }
  std::printf("revolved view: %d rings x %d copies, worst relative mismatch %.2e\n", n, copies, worst);
  EXPECT_LT(worst, 1e-12);

  // A new series in the same folder without the view leaves none of the old one.
  { VtkSeries again(dir.string(), "particles"); }
  EXPECT_FALSE(fs::exists(dir / "particles_revolved.pvd"));
  EXPECT_FALSE(fs::exists(dir / "particles_revolved_00000.vtu"));
  fs::remove_all(dir);
}

TEST(VtkOutput, IndexWrittenOnItsScheduleListsEverySnapshotAfterFlushAndRangesAreTheArrays) {
  Simulation sim(
      "[scene]\nend_time = 1e-6\n"
      "[[body]]\nname = \"bar\"\nmaterial = \"al\"\nmin = [0.0, 0.0]\nsize = [0.002, 0.004]\ncells = [4, 8]\n"
      "velocity = [0.0, -10.0]\n" +
      elastic_material());
  auto& p = sim.state.particles;
  auto& x = p.get<Field::Position>();
  auto& v = p.get<Field::Velocity>();
  auto& pr = p.get<Field::Pressure>();
  for (int j = 0; j < p.real_count(); ++j) {
    x[j] += Vec<2>(1e-6 * j, -2e-7 * (j % 5));  // a displacement that varies
    v[j] = Vec<2>(3.0 - x[j][0] * 2e3, -10.0 + x[j][1] * 1e3);
    pr[j] = 1e6 * std::sin(7.0 * j);
  }
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("thermosph_vtk_index_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto listed = [&] {
    const std::string index = read_text((dir / "particles.pvd").string());
    int count = 0;
    for (std::size_t at = index.find("<DataSet"); at != std::string::npos; at = index.find("<DataSet", at + 1)) ++count;
    return count;
  };
  {
    VtkSeries series(dir.string(), "particles");
    series.set_index_deferred(true);
    series.write(p, 0.0);
    series.flush();  // the caller's schedule writes it
    EXPECT_EQ(listed(), 1);
    series.write(p, 1e-6);
    series.write(p, 2e-6);
    EXPECT_EQ(listed(), 1);  // deferred: not yet
    EXPECT_TRUE(fs::exists(dir / "particles_00002.vtu"));
    series.flush();
    EXPECT_EQ(listed(), 3);
    series.set_index_deferred(false);
    series.write(p, 3e-6);
    EXPECT_EQ(listed(), 4);  // not deferred: after every snapshot
  }
  // The RangeMin / RangeMax the writer recorded (given to it, not computed by VTK) are
  // those of the arrays as read back: the values' range for one component, the L2
  // norms' for several.
  const std::string text = read_text((dir / "particles_00003.vtu").string());
  auto grid = read_grid((dir / "particles_00003.vtu").string());
  int checked = 0;
  for (const char* name : {"velocity", "pressure", "particle_id", "displacement"}) {
    const std::string tag = std::string("Name=\"") + name + "\"";
    const auto at = text.find(tag);
    ASSERT_NE(at, std::string::npos) << name;
    const auto lo_at = text.find("RangeMin=\"", at), hi_at = text.find("RangeMax=\"", at);
    const double lo = std::stod(text.substr(lo_at + 10)), hi = std::stod(text.substr(hi_at + 10));
    vtkDataArray* a = grid->GetPointData()->GetArray(name);
    ASSERT_TRUE(a) << name;
    double want_lo = 1e300, want_hi = -1e300;
    for (vtkIdType t = 0; t < a->GetNumberOfTuples(); ++t) {
      double q = 0.0;
      for (int c = 0; c < a->GetNumberOfComponents(); ++c) q += a->GetComponent(t, c) * a->GetComponent(t, c);
      q = a->GetNumberOfComponents() == 1 ? a->GetComponent(t, 0) : std::sqrt(q);
      want_lo = std::min(want_lo, q);
      want_hi = std::max(want_hi, q);
    }
    EXPECT_NEAR(lo, want_lo, 1e-9 * std::max(1.0, std::abs(want_lo))) << name;  // written with 11 digits
    EXPECT_NEAR(hi, want_hi, 1e-9 * std::max(1.0, std::abs(want_hi))) << name;
    EXPECT_LT(want_lo, want_hi) << name;  // a range that could be wrong
    ++checked;
  }
  EXPECT_EQ(checked, 4);
  fs::remove_all(dir);
}
