#include "io/vtk_output.hpp"

#include <vtkCellArray.h>
#include <vtkCellType.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkIdTypeArray.h>
#include <vtkInformation.h>
#include <vtkInformationVector.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkSmartPointer.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numbers>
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
  for (const std::string& index : {pvd_, dir_ + "/" + stem_ + "_revolved.pvd"}) {
    std::filesystem::remove(index, ec);
    std::filesystem::remove(index + ".tmp", ec);
  }
}

VtkSeries::VtkSeries(std::string dir, std::string stem, std::vector<std::pair<double, std::string>> entries)
    : dir_(std::move(dir)), stem_(std::move(stem)), entries_(std::move(entries)) {
  pvd_ = dir_ + "/" + stem_ + ".pvd";
  remove_unlisted_snapshots();  // those written after the checkpoint
  write_index();
}

void VtkSeries::set_revolved_copies(int copies) {
  if (copies < 0 || copies > 3600) throw std::invalid_argument("revolved copies must be in [0, 3600]");
  revolved_copies_ = copies;
  write_index();
}

std::string VtkSeries::revolved_name(const std::string& name) const {
  return stem_ + "_revolved" + name.substr(stem_.size());  // <stem>_NNNNN.vtu -> <stem>_revolved_NNNNN.vtu
}

void VtkSeries::remove_unlisted_snapshots() {
  // VTK's own error prints (pipeline dumps) are replaced by our one-line messages.
  vtkObject::GlobalWarningDisplayOff();
  namespace fs = std::filesystem;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    std::string name = entry.path().filename().string();
    // The revolved view's snapshots go with the (r, z) ones they revolve.
    const std::string revolved_prefix = stem_ + "_revolved_";
    if (name.rfind(revolved_prefix, 0) == 0) name = stem_ + "_" + name.substr(revolved_prefix.size());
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

// The arrays are filled through their raw buffers (GetPointer after SetNumberOfTuples):
// VTK's per-tuple SetTuple / SetValue / InsertNextCell are virtual calls per value
// (perf of bar_wall writing every 0.1 us: SetTuple alone 0.8% of the run).

template <int D, Field F>
void add_scalar(const ParticleStore<D>& p, vtkPointData* pd) {
  if (!p.has(F)) return;
  const auto& v = p.template get<F>();
  auto a = make_array(field_info(F).vtk_name.data(), 1, p.real_count());
  std::copy(v.begin(), v.begin() + p.real_count(), a->GetPointer(0));
  pd->AddArray(a);
}

/// A D-vector field as VTK's 3-vectors (z = 0 in 2D).
template <int D>
void fill_vectors(const Array<Vec<D>>& v, int n, double* out) {
  for (int j = 0; j < n; ++j) {
    for (int d = 0; d < 3; ++d) out[3 * j + d] = d < D ? v[j][d] : 0.0;
  }
}

template <int D, Field F>
void add_vector(const ParticleStore<D>& p, vtkPointData* pd) {
  if (!p.has(F)) return;
  auto a = make_array(field_info(F).vtk_name.data(), 3, p.real_count());
  fill_vectors<D>(p.template get<F>(), p.real_count(), a->GetPointer(0));
  pd->AddArray(a);
}

template <int D, Field F>
void add_integer(const ParticleStore<D>& p, vtkPointData* pd) {
  if (!p.has(F)) return;
  const auto& v = p.template get<F>();
  vtkNew<vtkIntArray> a;
  a->SetName(field_info(F).vtk_name.data());
  a->SetNumberOfTuples(p.real_count());
  std::copy(v.begin(), v.begin() + p.real_count(), a->GetPointer(0));
  pd->AddArray(a);
}

/// n vertex cells, one per point: offsets 0..n, connectivity 0..n-1.
vtkNew<vtkCellArray> vertex_cells(vtkIdType n) {
  vtkNew<vtkIdTypeArray> offsets, connectivity;
  offsets->SetNumberOfTuples(n + 1);
  connectivity->SetNumberOfTuples(n);
  vtkIdType* o = offsets->GetPointer(0);
  vtkIdType* c = connectivity->GetPointer(0);
  for (vtkIdType j = 0; j < n; ++j) {
    o[j] = j;
    c[j] = j;
  }
  o[n] = n;
  vtkNew<vtkCellArray> cells;
  cells->SetData(offsets, connectivity);
  return cells;
}

/// The (r, z) grid revolved about the y axis, `copies` points per ring (see the header):
/// 3-component arrays as (r, z, 0) vectors, 9-component ones as (r, z, theta) tensors,
/// the rest repeated.
vtkNew<vtkUnstructuredGrid> revolved(vtkUnstructuredGrid* rz, int copies) {
  const vtkIdType n = rz->GetNumberOfPoints(), total = n * copies;
  vtkNew<vtkUnstructuredGrid> grid;
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  points->SetNumberOfPoints(total);
  std::vector<double> c(copies), s(copies);
  for (int k = 0; k < copies; ++k) {
    c[k] = std::cos(2.0 * std::numbers::pi * k / copies);
    s[k] = std::sin(2.0 * std::numbers::pi * k / copies);
  }
  for (int k = 0; k < copies; ++k)
    for (vtkIdType j = 0; j < n; ++j) {
      double q[3];
      rz->GetPoint(j, q);
      points->SetPoint(k * n + j, q[0] * c[k], q[1], q[0] * s[k]);
    }
  grid->SetPoints(points);
  grid->SetCells(VTK_VERTEX, vertex_cells(total));
  vtkPointData* from = rz->GetPointData();
  for (int a = 0; a < from->GetNumberOfArrays(); ++a) {
    vtkDataArray* in = from->GetArray(a);
    const int nc = in->GetNumberOfComponents();
    vtkSmartPointer<vtkDataArray> out;
    out.TakeReference(in->NewInstance());
    out->SetName(in->GetName());
    out->SetNumberOfComponents(nc);
    out->SetNumberOfTuples(total);
    std::vector<double> t(nc), r(nc);
    for (int k = 0; k < copies; ++k) {
      // Q = [e_r e_z e_theta] in (x, y, z): e_r = (c, 0, s), e_z = (0, 1, 0), e_theta = (-s, 0, c).
      const double Q[3][3] = {{c[k], 0.0, -s[k]}, {0.0, 1.0, 0.0}, {s[k], 0.0, c[k]}};
      for (vtkIdType j = 0; j < n; ++j) {
        in->GetTuple(j, t.data());
        if (nc == 3) {
          for (int i = 0; i < 3; ++i) r[i] = Q[i][0] * t[0] + Q[i][1] * t[1];  // (v_r, v_z, 0)
        } else if (nc == 9) {
          for (int i = 0; i < 3; ++i)
            for (int l = 0; l < 3; ++l) {
              double sum = 0.0;
              for (int a2 = 0; a2 < 3; ++a2)
                for (int b2 = 0; b2 < 3; ++b2) sum += Q[i][a2] * t[3 * a2 + b2] * Q[l][b2];
              r[3 * i + l] = sum;
            }
        } else {
          r = t;
        }
        out->SetTuple(k * n + j, r.data());
      }
    }
    grid->GetPointData()->AddArray(out);
  }
  return grid;
}

/// VTK's own threads off (its Sequential backend) unless VTK_SMP_BACKEND_IN_USE says
/// otherwise: a snapshot is a few ms of work, and after each one VTK's TBB workers
/// spin in sched_yield for a while on the cores the OpenMP threads compute on (perf,
/// bar_wall writing every 0.1 us: one TBB thread 12% of all samples; 2.29-2.35 s
/// with the Sequential backend against 2.46-2.47 s).
/// (VTK 9.1's vtkSMPTools.h does not compile as C++20, so its SetBackend is out of
/// reach: VTK reads the variable when its SMP layer first starts, after this.)
void keep_vtk_sequential() {
  static const bool once = [] { return ::setenv("VTK_SMP_BACKEND_IN_USE", "Sequential", 0) == 0; }();
  (void)once;
}

/// Give `a` the range VTK's XML writer records for it (RangeMin/RangeMax: the values'
/// range for one component, that of the tuples' L2 norms for several), cached in the
/// array's information where vtkDataArray::GetRange looks before it computes one.
/// VTK's own computation starts its SMP layer per array, and that asks for
/// std::thread::hardware_concurrency, which glibc answers by reading
/// /sys/devices/system/cpu/online: perf of two_bars writing every 0.05 us, 8% of all
/// samples in those reads, 10% in ComputeRange. The same values as VTK's (its order of
/// operations: the squared norm summed over the components in order, then the square
/// root of its least and greatest; the .vtu files are the same bytes). A value that is
/// not a number leaves the range to VTK (it skips them).
void cache_range(vtkDataArray* a) {
  const vtkIdType tuples = a->GetNumberOfTuples();
  const int components = a->GetNumberOfComponents();
  if (tuples == 0) return;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  auto scan = [&](const auto* v) {
    for (vtkIdType t = 0; t < tuples; ++t) {
      double q;
      if (components == 1) {
        q = static_cast<double>(v[t]);
      } else {
        q = 0.0;
        for (int c = 0; c < components; ++c) {
          const double x = static_cast<double>(v[t * components + c]);
          q += x * x;
        }
      }
      if (std::isnan(q)) return false;
      lo = std::min(lo, q);
      hi = std::max(hi, q);
    }
    return true;
  };
  bool ok = false;
  if (auto* d = vtkDoubleArray::SafeDownCast(a))
    ok = scan(d->GetPointer(0));
  else if (auto* i = vtkIntArray::SafeDownCast(a))
    ok = scan(i->GetPointer(0));
  if (!ok) return;
  vtkInformation* info = a->GetInformation();
  if (components == 1) {
    vtkInformationVector* per_component = info->Get(vtkAbstractArray::PER_COMPONENT());
    if (!per_component) {
      vtkNew<vtkInformationVector> fresh;
      info->Set(vtkAbstractArray::PER_COMPONENT(), fresh);
      per_component = fresh;
    }
    per_component->SetNumberOfInformationObjects(1);
    const double range[2] = {lo, hi};
    per_component->GetInformationObject(0)->Set(vtkDataArray::COMPONENT_RANGE(), range, 2);
  } else {
    const double range[2] = {std::sqrt(lo), std::sqrt(hi)};
    info->Set(vtkDataArray::L2_NORM_RANGE(), range, 2);
  }
}

/// Write `grid` to dir/name atomically (a failed or truncated file is never renamed into place).
void write_grid(vtkUnstructuredGrid* grid, const std::string& dir, const std::string& name) {
  keep_vtk_sequential();
  cache_range(grid->GetPoints()->GetData());
  vtkPointData* pd = grid->GetPointData();
  for (int a = 0; a < pd->GetNumberOfArrays(); ++a) cache_range(pd->GetArray(a));
  const std::string path = dir + "/" + name;
  vtkNew<vtkXMLUnstructuredGridWriter> writer;
  // Into memory, then one checked write (write_file_atomic): to a file VTK's writer
  // issues hundreds of small writes and seeks per snapshot (perf: the system calls they
  // make about a fifth of all samples of bar_wall writing every 0.1 us).
  writer->WriteToOutputStringOn();
  writer->SetInputData(grid);
  // Appended raw data (no base64): inline binary data is base64-encoded by VTK a few
  // bytes per stream write, which with LZ4 was most of a snapshot's cost (perf: base64
  // and iostream character writes 21% of an output-heavy run, LZ4 7%). ParaView and
  // VTK's reader read appended raw data natively.
  writer->SetDataModeToAppended();
  writer->EncodeAppendedDataOff();
  // LZ4: snapshot writes sit on the time loop; LZ4 is several times faster than
  // zlib for a similar ratio on these arrays, and ParaView reads it natively.
  writer->SetCompressorTypeToLZ4();
  // Check VTK's error code as well as its return; the bytes then go through
  // write_file_atomic, which checks every call (a full disk) and never renames a short
  // file into place.
  const int ok = writer->Write();
  const unsigned long code = writer->GetErrorCode();
  if (ok != 1 || code != vtkErrorCode::NoError)
    throw std::runtime_error(
        "cannot write " + path + ": " +
        (code != vtkErrorCode::NoError ? vtkErrorCode::GetStringFromErrorCode(code) : "the VTK writer failed"));
  write_file_atomic(path, writer->GetOutputString());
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
  fill_vectors<D>(x, n, vtkDoubleArray::SafeDownCast(points->GetData())->GetPointer(0));
  grid->SetPoints(points);
  grid->SetCells(VTK_VERTEX, vertex_cells(n));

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
  add_scalar<D, Field::ArtificialStressWork>(p, pd);  // with the artificial stress only
  add_scalar<D, Field::HourglassWork>(p, pd);         // total Lagrangian only
  add_scalar<D, Field::RingMass>(p, pd);              // axisymmetric only
  add_scalar<D, Field::HoopStrainRate>(p, pd);        // axisymmetric only
  add_integer<D, Field::BodyId>(p, pd);
  add_integer<D, Field::ParticleId>(p, pd);
  if (p.has(Field::ReferencePosition)) {
    const auto& x0 = p.template get<Field::ReferencePosition>();
    auto a = make_array("displacement", 3, n);
    double* u = a->GetPointer(0);
    for (int j = 0; j < n; ++j)
      for (int d = 0; d < 3; ++d) u[3 * j + d] = d < D ? x[j][d] - x0[j][d] : 0.0;
    pd->AddArray(a);
  }
  if (p.has(Field::DeformationGradient)) {  // total Lagrangian: F as a 3x3 tensor (F_zz = 1 in 2D) and J = det F
    const auto& F = p.template get<Field::DeformationGradient>();
    auto f = make_array("deformation_gradient", 9, n);
    auto jac = make_array("jacobian", 1, n);
    double* fr = f->GetPointer(0);
    double* jr = jac->GetPointer(0);
    for (int j = 0; j < n; ++j) {
      double* t = fr + 9 * j;
      for (int i = 0; i < 9; ++i) t[i] = i == 8 ? 1.0 : 0.0;
      for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b) t[3 * a + b] = F[j](a, b);
      jr[j] = F[j].determinant();
    }
    pd->AddArray(f);
    pd->AddArray(jac);
  }
  if (p.has(Field::DeviatoricStress) && p.has(Field::Pressure)) {
    const auto& S = p.template get<Field::DeviatoricStress>();
    const auto& pr = p.template get<Field::Pressure>();
    auto stress = make_array("stress", 9, n);
    auto vm = make_array("von_mises_stress", 1, n);
    double* sr = stress->GetPointer(0);
    double* vr = vm->GetPointer(0);
    for (int j = 0; j < n; ++j) {
      const Mat3 sigma = S[j] - pr[j] * Mat3::Identity();
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) sr[9 * j + 3 * a + b] = sigma(a, b);
      vr[j] = von_mises(S[j]);
    }
    pd->AddArray(stress);
    pd->AddArray(vm);
  }

  char name[64];
  std::snprintf(name, sizeof name, "%s_%05d.vtu", stem_.c_str(), static_cast<int>(entries_.size()));
  write_grid(grid, dir_, name);
  if (D == 2 && revolved_copies_ > 0) {
    try {
      write_grid(revolved(grid, revolved_copies_), dir_, revolved_name(name));
    } catch (...) {
      std::remove((dir_ + "/" + name).c_str());
      throw;
    }
  }
  entries_.emplace_back(time, name);
  index_stale_ = true;
  if (index_deferred_) return;
  try {
    write_index();
  } catch (...) {
    // Keep the index and the series consistent: the snapshot it could not list goes.
    entries_.pop_back();
    std::remove((dir_ + "/" + name).c_str());
    if (revolved_copies_ > 0) std::remove((dir_ + "/" + revolved_name(name)).c_str());
    throw;
  }
}

void VtkSeries::flush() {
  if (index_stale_) write_index();
}

void VtkSeries::write_index() {
  auto index = [&](bool revolved_view) {
    std::ostringstream out;
    out.precision(12);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  "
           "<Collection>\n";
    for (const auto& [t, file] : entries_)
      out << "    <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\""
          << (revolved_view ? revolved_name(file) : file) << "\"/>\n";
    out << "  </Collection>\n</VTKFile>\n";
    return out.str();
  };
  write_file_atomic(pvd_, index(false));
  if (revolved_copies_ > 0) write_file_atomic(revolved_pvd_path(), index(true));
  index_stale_ = false;
}

template void VtkSeries::write<2>(const ParticleStore<2>&, double);
template void VtkSeries::write<3>(const ParticleStore<3>&, double);

}  // namespace thermosph
