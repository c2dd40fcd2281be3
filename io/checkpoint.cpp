#include "io/checkpoint.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "io/atomic_file.hpp"
#include "mechanics/passes.hpp"
#include "mechanics/total_lagrangian.hpp"
#include "sph/errors.hpp"
#include "thermosph_version.hpp"

namespace thermosph {

namespace {

constexpr char magic[8] = {'T', 'S', 'P', 'H', 'C', 'K', 'P', '1'};

// Native-endian, length-prefixed binary; POD values only.
class Out {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    buf_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void bytes(const void* p, std::size_t n) {
    put<std::uint64_t>(n);
    buf_.append(static_cast<const char*>(p), n);
  }
  void text(const std::string& s) { bytes(s.data(), s.size()); }
  /// Magic, program version, scene fingerprint and kind of run: what a restart checks.
  void header(const std::string& fingerprint, const char* kind) {
    bytes(magic, sizeof magic);
    text(THERMOSPH_VERSION);
    text(fingerprint);
    text(kind);
  }
  /// The .pvd's (time, file) entries.
  void entries(const std::vector<std::pair<double, std::string>>& list) {
    put<std::uint64_t>(list.size());
    for (const auto& [t, name] : list) {
      put(t);
      text(name);
    }
  }
  const std::string& str() const { return buf_; }

 private:
  std::string buf_;
};

class In {
 public:
  In(std::string data, std::string path) : buf_(std::move(data)), path_(std::move(path)) {}
  template <class T>
  T get() {
    T v;
    need(sizeof(T));
    std::memcpy(&v, buf_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string text() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s = buf_.substr(at_, n);
    at_ += n;
    return s;
  }
  std::vector<std::pair<double, std::string>> entries() {
    std::vector<std::pair<double, std::string>> list(get<std::uint64_t>());
    for (auto& [t, name] : list) {
      t = get<double>();
      name = text();
    }
    return list;
  }
  void bytes_into(void* p, std::size_t expected) {
    const auto n = get<std::uint64_t>();
    if (n != expected)
      damaged("a field's size differs from this scene's (" + std::to_string(n) + " bytes, expected " +
              std::to_string(expected) + ")");
    need(n);
    std::memcpy(p, buf_.data() + at_, n);
    at_ += n;
  }
  [[noreturn]] void damaged(const std::string& why) const {
    throw ConfigError("--restart", path_, "not a usable checkpoint of this scene: " + why, path_, 0);
  }

 private:
  void need(std::uint64_t n) const {
    if (at_ + n > buf_.size()) damaged("truncated");
  }
  std::string buf_, path_;
  std::size_t at_ = 0;
};

bool keeps_fingerprint(const std::string& override_spec) {
  for (const char* key : {"scene.end_time=", "scene.max_steps=", "output.checkpoint_interval="})
    if (override_spec.rfind(key, 0) == 0) return false;
  return true;
}

}  // namespace

std::string scene_fingerprint(const std::string& scene_text, const std::vector<std::string>& overrides) {
  // FNV-1a over the file and the overrides that change the physics.
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const std::string& s) {
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    h = (h ^ 0xff) * 1099511628211ull;
  };
  mix(scene_text);
  std::vector<std::string> kept;
  for (const auto& o : overrides)
    if (keeps_fingerprint(o)) kept.push_back(o);
  std::sort(kept.begin(), kept.end());
  for (const auto& o : kept) mix(o);
  std::ostringstream s;
  s << std::hex << h;
  return s.str();
}

template <int D>
void write_checkpoint(const std::string& path, const std::string& fingerprint, const RunResume& run,
                      const MechanicsState<D>& s, const ThermalCoupling<D>* coupling) {
  Out o;
  o.header(fingerprint, "particles");
  // Runner.
  o.put(run.phase);
  for (double v : {run.phase_start, run.next_snapshot, run.next_record, run.last_snapshot_time, run.last_record_time,
                   run.kinetic0})
    o.put(v);
  o.entries(run.vtk_entries);
  o.text(run.history);
  o.text(run.energy);
  o.text(run.extra);
  // Mechanics clocks, neighbour-list state, accounts, wall defaults.
  const auto& p = s.particles;
  const int n = p.real_count();
  o.put(n);
  o.put(s.time);
  o.put(s.dt);
  o.put(s.step);
  o.put(s.rebuilds);
  o.put(s.skin_distance);
  o.put(s.search_radius);
  o.put(s.kernel_at_spacing_unit);
  o.put(s.energy);
  o.put<std::uint64_t>(s.walls.size());
  for (const auto& w : s.walls) {
    o.put(w.strength);
    o.put(w.range);
  }
  o.bytes(s.index_of_id.data(), s.index_of_id.size() * sizeof(int));
  o.bytes(s.position_at_build.data(), s.position_at_build.size() * sizeof(Vec<D>));
  // The unilateral-contact flags of the last step (per list entry; the list is
  // rebuilt in the same order), read by conduction between bodies.
  o.bytes(s.contact_active.data(), s.contact_active.size());
  // A total-Lagrangian rigid ghost wall's contacts (the entries follow from X alone).
  const auto& mirror = s.reference.mirror;
  o.put<std::uint64_t>(mirror.particle.size());
  o.bytes(mirror.engaged.data(), mirror.engaged.size());
  o.bytes(mirror.engage_distance.data(), mirror.engage_distance.size() * sizeof(double));
  o.bytes(mirror.push.data(), mirror.push.size() * sizeof(double));
  o.bytes(mirror.f_offset.data(), mirror.f_offset.size() * sizeof(Mat<D>));
  o.put(mirror.releases);
  o.put(mirror.engagements);
  o.put(mirror.last_release_time);
  // Every allocated field, real rows.
  int fields = 0;
  for (int f = 0; f < static_cast<int>(Field::Count); ++f) fields += p.has(static_cast<Field>(f));
  o.put(fields);
  for (int f = 0; f < static_cast<int>(Field::Count); ++f) {
    const Field field = static_cast<Field>(f);
    if (!p.has(field)) continue;
    o.put(f);
    o.bytes(p.row_data(field), p.row_bytes(field) * static_cast<std::size_t>(n));
  }
  // Coupling.
  o.put<std::uint8_t>(coupling ? 1 : 0);
  if (coupling) o.put(coupling->snapshot());
  write_file_atomic(path, o.str());
}

namespace {

// Open a checkpoint and check its magic, program version, scene fingerprint and kind.
In open_checkpoint(const std::string& path, const std::string& fingerprint, const char* kind) {
  std::ifstream file(path, std::ios::binary);
  if (!file)
    throw ConfigError("--restart", path, "no checkpoint to continue from (is this the run's folder?)", path, 0);
  std::stringstream buf;
  buf << file.rdbuf();
  In in(buf.str(), path);
  char m[sizeof magic];
  in.bytes_into(m, sizeof magic);
  if (std::memcmp(m, magic, sizeof magic) != 0) in.damaged("not a thermosph checkpoint");
  const std::string version = in.text();
  if (version != THERMOSPH_VERSION)
    in.damaged("written by thermosph " + version + ", this is " + std::string(THERMOSPH_VERSION));
  if (in.text() != fingerprint)
    in.damaged(
        "written for another scene (its file or its --set overrides differ; only scene.end_time, "
        "scene.max_steps and output.checkpoint_interval may change)");
  if (in.text() != kind) in.damaged("written by a run of another physics");
  return in;
}

}  // namespace

template <int D>
void read_checkpoint(const std::string& path, const std::string& fingerprint, RunResume& run, MechanicsState<D>& s,
                     ThermalCoupling<D>* coupling) {
  In in = open_checkpoint(path, fingerprint, "particles");
  run.phase = in.get<int>();
  for (double* v : {&run.phase_start, &run.next_snapshot, &run.next_record, &run.last_snapshot_time,
                    &run.last_record_time, &run.kinetic0})
    *v = in.get<double>();
  run.vtk_entries = in.entries();
  run.history = in.text();
  run.energy = in.text();
  run.extra = in.text();
  auto& p = s.particles;
  const int n = in.get<int>();
  if (n != p.real_count())
    in.damaged(std::to_string(n) + " particles, the scene has " + std::to_string(p.real_count()));
  s.time = in.get<double>();
  s.dt = in.get<double>();
  s.step = in.get<long>();
  s.rebuilds = in.get<long>();
  s.skin_distance = in.get<double>();
  s.search_radius = in.get<double>();
  s.kernel_at_spacing_unit = in.get<double>();
  s.energy = in.get<EnergyAccounts>();
  if (in.get<std::uint64_t>() != s.walls.size()) in.damaged("the number of walls differs");
  for (auto& w : s.walls) {
    w.strength = in.get<double>();
    w.range = in.get<double>();
  }
  // index_of_id and position_at_build: sized from the scene.
  int max_id = 0;
  const auto& id0 = p.template get<Field::ParticleId>();
  for (int j = 0; j < n; ++j) max_id = std::max(max_id, id0[j]);
  s.index_of_id.assign(max_id + 1, -1);
  in.bytes_into(s.index_of_id.data(), s.index_of_id.size() * sizeof(int));
  // (A total-Lagrangian state builds a current-position list only for a coupled scene's
  // conduction: without coupling it has none.)
  const bool total_lagrangian = s.options.formulation == Formulation::TotalLagrangian;
  s.position_at_build.resize(total_lagrangian && !coupling ? 0 : n);
  in.bytes_into(s.position_at_build.data(), s.position_at_build.size() * sizeof(Vec<D>));
  const std::string contact = in.text();
  const auto mirror_entries = in.get<std::uint64_t>();
  const std::string mirror_engaged = in.text();
  const std::string mirror_distance = in.text();
  const std::string mirror_push = in.text();
  const std::string mirror_offset = in.text();
  const long mirror_releases = in.get<long>(), mirror_engagements = in.get<long>();
  const double mirror_last_release = in.get<double>();
  p.resize(n, 0);
  const int fields = in.get<int>();
  for (int i = 0; i < fields; ++i) {
    const int f = in.get<int>();
    if (f < 0 || f >= static_cast<int>(Field::Count) || !p.has(static_cast<Field>(f)))
      in.damaged("it holds a field this scene does not allocate");
    const Field field = static_cast<Field>(f);
    in.bytes_into(p.row_data(field), p.row_bytes(field) * static_cast<std::size_t>(n));
  }
  const bool has_coupling = in.get<std::uint8_t>() != 0;
  if (has_coupling != (coupling != nullptr)) in.damaged("the physics differs");
  s.force_rebuild = false;
  if (total_lagrangian) {
    // The reference pairs and their kernel values follow from X alone; F, L and rho are
    // restored fields, and the next step recomputes them before any use. A coupled scene's
    // conduction list is rebuilt exactly as it was built (as the updated-Lagrangian one).
    build_reference_configuration(s);
    auto& mirror = s.reference.mirror;
    if (mirror_entries != mirror.particle.size() || mirror_engaged.size() != mirror_entries ||
        mirror_distance.size() != mirror_entries * sizeof(double) ||
        mirror_push.size() != mirror_entries * sizeof(double) ||
        mirror_offset.size() != mirror.f_offset.size() * sizeof(Mat<D>))
      in.damaged("its rigid ghost wall contacts differ from the scene's (" + std::to_string(mirror.particle.size()) +
                 " entries, " + std::to_string(mirror_entries) + " saved)");
    if (mirror_entries > 0) {
      mirror.engaged.assign(mirror_engaged.begin(), mirror_engaged.end());
      std::memcpy(mirror.engage_distance.data(), mirror_distance.data(), mirror_distance.size());
      std::memcpy(mirror.push.data(), mirror_push.data(), mirror_push.size());
      std::memcpy(static_cast<void*>(mirror.f_offset.data()), mirror_offset.data(), mirror_offset.size());
      mirror.releases = mirror_releases;
      mirror.engagements = mirror_engagements;
      mirror.last_release_time = mirror_last_release;
      apply_mirror_engagement(s);
    }
    if (coupling) current_configuration_kernels(s, /*restore=*/true);
    if (coupling) coupling->restore(in.template get<typename ThermalCoupling<D>::Snapshot>());
    return;
  }
  restore_neighbours(s);
  // Kernel values at the current positions, as the last step left them (the
  // gradient correction, a store field, is restored and recomputed by the next step).
  evaluate_pair_kernel<D>(s.options.kernel, p.template get<Field::Position>(), p.template get<Field::SmoothingLength>(),
                          s.neighbours, s.kernel);
  if (!contact.empty() && contact.size() != s.neighbours.entries())
    in.damaged("the neighbour list rebuilt differently (" + std::to_string(s.neighbours.entries()) + " entries, " +
               std::to_string(contact.size()) + " saved)");
  s.contact_active.assign(contact.begin(), contact.end());
  if (coupling) coupling->restore(in.template get<typename ThermalCoupling<D>::Snapshot>());
}

#define THERMOSPH_INSTANTIATE(D)                                                                           \
  template void write_checkpoint<D>(const std::string&, const std::string&, const RunResume&,              \
                                    const MechanicsState<D>&, const ThermalCoupling<D>*);                  \
  template void read_checkpoint<D>(const std::string&, const std::string&, RunResume&, MechanicsState<D>&, \
                                   ThermalCoupling<D>*);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

void write_thermal_checkpoint(const std::string& path, const std::string& fingerprint, const ThermalResume& run) {
  Out o;
  o.header(fingerprint, "thermal");
  o.put(run.next_output);
  o.put(run.time);
  o.put(run.heat0);
  o.put(run.solver);
  o.bytes(run.temperature.data(), run.temperature.size() * sizeof(double));
  o.entries(run.vtk_entries);
  o.text(run.history);
  write_file_atomic(path, o.str());
}

void read_thermal_checkpoint(const std::string& path, const std::string& fingerprint, ThermalResume& run,
                             std::size_t unknowns) {
  In in = open_checkpoint(path, fingerprint, "thermal");
  run.next_output = in.get<int>();
  run.time = in.get<double>();
  run.heat0 = in.get<double>();
  run.solver = in.get<HeatSolverStats>();
  run.temperature.resize(unknowns);
  in.bytes_into(run.temperature.data(), unknowns * sizeof(double));
  run.vtk_entries = in.entries();
  run.history = in.text();
}

}  // namespace thermosph
