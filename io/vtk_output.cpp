#include "io/vtk_output.hpp"

#include <vtkCellArray.h>
#include <vtkCellType.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "mechanics/material.hpp"

namespace thermosph {

VtkSeries::VtkSeries(std::string dir, std::string stem) : dir_(std::move(dir)), stem_(std::move(stem)) {
  pvd_ = dir_ + "/" + stem_ + ".pvd";
  // A rerun into the same folder starts a new series: remove this series' own old
  // snapshots and index so none outlives the new one (a rerun with output.vtk =
  // false writes none). Nothing else.
  remove_unlisted_snapshots();
  std::error_code ec;
  std::filesystem::remove(pvd_, ec);
  std::filesystem::remove(pvd_ + ".tmp", ec);
}

VtkSeries::VtkSeries(std::string dir, std::string stem, std::vector<std::pair<double, std::string>> entries)
    : dir_(std::move(dir)), stem_(std::move(stem)), entries_(std::move(entries)) {
  pvd_ = dir_ + "/" + stem_ + ".pvd";
  remove_unlisted_snapshots();  // those written after the checkpoint
  write_index();
}

void VtkSeries::remove_unlisted_snapshots() {
  // VTK's own error prints (pipeline dumps) are replaced by our one-line messages.
  vtkObject::GlobalWarningDisplayOff();
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const std::string name = entry.path().filename().string();
    const std::string prefix = stem_ + "_";
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // NNNNN.vtu or NNNNN.vtu.tmp
    const bool ours = rest.size() >= 9 && std::all_of(rest.begin(), rest.begin() + 5, ::isdigit) &&
                      (rest.substr(5) == ".vtu" || rest.substr(5) == ".vtu.tmp");
    const bool listed = std::any_of(entries_.begin(), entries_.end(), [&](const auto& e) { return e.second == name; });
    if (ours && !listed) fs::remove(entry.path(), ec);
  }
}

namespace {

vtkNew<vtkDoubleArray> make_array(const char* name, int components, vtkIdType n) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(n);
  return a;
}

template <int D, Field F>
void add_scalar(const ParticleStore<D>& p, vtkPointData* pd) {
  if (!p.has(F)) return;
  const auto& v = p.template get<F>();
  auto a = make_array(field_info(F).vtk_name.data(), 1, p.real_count());
  for (int j = 0; j < p.real_count(); ++j) a->SetValue(j, v[j]);
  pd->AddArray(a);
}

template <int D, Field F>
void add_vector(const ParticleStore<D>& p, vtkPointData* pd) {
  if (!p.has(F)) return;
  const auto& v = p.template get<F>();
  auto a = make_array(field_info(F).vtk_name.data(), 3, p.real_count());
  for (int j = 0; j < p.real_count(); ++j) {
    double t[3] = {0, 0, 0};
    for (int d = 0; d < D; ++d) t[d] = v[j][d];
    a->SetTuple(j, t);
  }
  pd->AddArray(a);
}

template <int D, Field F>
void add_integer(const ParticleStore<D>& p, vtkPointData* pd) {
  if (!p.has(F)) return;
  const auto& v = p.template get<F>();
  vtkNew<vtkIntArray> a;
  a->SetName(field_info(F).vtk_name.data());
  a->SetNumberOfTuples(p.real_count());
  for (int j = 0; j < p.real_count(); ++j) a->SetValue(j, v[j]);
  pd->AddArray(a);
}

}  // namespace

template <int D>
void VtkSeries::write(const ParticleStore<D>& p, double time) {
  const int n = p.real_count();
  vtkNew<vtkUnstructuredGrid> grid;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(n);
  const auto& x = p.template get<Field::Position>();
  for (int j = 0; j < n; ++j) {
    double t[3] = {0, 0, 0};
    for (int d = 0; d < D; ++d) t[d] = x[j][d];
    points->SetPoint(j, t);
  }
  grid->SetPoints(points);
  vtkNew<vtkCellArray> cells;
  for (vtkIdType j = 0; j < n; ++j) cells->InsertNextCell(1, &j);
  grid->SetCells(VTK_VERTEX, cells);

  vtkPointData* pd = grid->GetPointData();
  add_vector<D, Field::Velocity>(p, pd);
  add_scalar<D, Field::Density>(p, pd);
  add_scalar<D, Field::Pressure>(p, pd);
  add_scalar<D, Field::EffectivePlasticStrain>(p, pd);
  add_scalar<D, Field::PlasticWork>(p, pd);
  add_scalar<D, Field::PlasticWorkRate>(p, pd);
  add_scalar<D, Field::InternalEnergy>(p, pd);
  add_scalar<D, Field::SmoothingLength>(p, pd);
  add_scalar<D, Field::Temperature>(p, pd);
  add_scalar<D, Field::HeatSourceRate>(p, pd);
  add_scalar<D, Field::FlowStress>(p, pd);
  add_scalar<D, Field::ConvectionArea>(p, pd);
  add_scalar<D, Field::ViscosityAlpha>(p, pd);
  add_scalar<D, Field::RingMass>(p, pd);        // axisymmetric only
  add_scalar<D, Field::HoopStrainRate>(p, pd);  // axisymmetric only
  add_integer<D, Field::BodyId>(p, pd);
  add_integer<D, Field::ParticleId>(p, pd);
  if (p.has(Field::ReferencePosition)) {
    const auto& x0 = p.template get<Field::ReferencePosition>();
    auto a = make_array("displacement", 3, n);
    for (int j = 0; j < n; ++j) {
      double t[3] = {0, 0, 0};
      for (int d = 0; d < D; ++d) t[d] = x[j][d] - x0[j][d];
      a->SetTuple(j, t);
    }
    pd->AddArray(a);
  }
  if (p.has(Field::DeviatoricStress) && p.has(Field::Pressure)) {
    const auto& S = p.template get<Field::DeviatoricStress>();
    const auto& pr = p.template get<Field::Pressure>();
    auto stress = make_array("stress", 9, n);
    auto vm = make_array("von_mises_stress", 1, n);
    for (int j = 0; j < n; ++j) {
      const Mat3 sigma = S[j] - pr[j] * Mat3::Identity();
      double t[9];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) t[3 * a + b] = sigma(a, b);
      stress->SetTuple(j, t);
      vm->SetValue(j, von_mises(S[j]));
    }
    pd->AddArray(stress);
    pd->AddArray(vm);
  }

  char name[64];
  std::snprintf(name, sizeof name, "%s_%05d.vtu", stem_.c_str(), static_cast<int>(entries_.size()));
  const std::string path = dir_ + "/" + name, tmp = path + ".tmp";
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  writer->SetFileName(tmp.c_str());
  writer->SetInputData(grid);
  writer->SetDataModeToBinary();
  // LZ4: snapshot writes sit on the time loop; LZ4 is several times faster than
  // zlib for a similar ratio on these arrays, and ParaView reads it natively.
  writer->SetCompressorTypeToLZ4();
  // VTK can report success for a file it truncated (a full disk): check its error
  // code too, and never rename a failed file into place.
  const int ok = writer->Write();
  const unsigned long code = writer->GetErrorCode();
  if (ok != 1 || code != vtkErrorCode::NoError) {
    std::remove(tmp.c_str());
    throw std::runtime_error(
        "cannot write " + tmp + ": " +
        (code != vtkErrorCode::NoError ? vtkErrorCode::GetStringFromErrorCode(code) : "the VTK writer failed"));
  }
  commit_file(tmp, path);
  entries_.emplace_back(time, name);
  try {
    write_index();
  } catch (...) {
    // Keep the index and the series consistent: the snapshot it could not list goes.
    entries_.pop_back();
    std::remove(path.c_str());
    throw;
  }
}

void VtkSeries::write_index() {
  std::ostringstream out;
  out.precision(12);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  "
         "<Collection>\n";
  for (const auto& [t, file] : entries_)
    out << "    <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\"" << file << "\"/>\n";
  out << "  </Collection>\n</VTKFile>\n";
  write_file_atomic(pvd_, out.str());
}

template void VtkSeries::write<2>(const ParticleStore<2>&, double);
template void VtkSeries::write<3>(const ParticleStore<3>&, double);

}  // namespace thermosph
