// The revolved view of an axisymmetric snapshot: every ring drawn as N points around
// the y axis, its vectors and stress tensors rotated with it (io/vtk_output.hpp).
// Read back through VTK's own reader and checked against the (r, z) snapshot: positions
// on the ring's circle, v . e_r = v_r and v . e_theta = 0, the tensor's components in
// (e_r, e_z, e_theta) the (r, z, theta) ones, its invariants unchanged.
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
