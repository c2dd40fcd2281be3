#pragma once
// ParaView output: one binary, LZ4-compressed VTK XML unstructured grid (.vtu)
// of vertex cells per snapshot, and a .pvd collection indexing them by time.
// Both are written atomically. VTK stays out of this header.
#include <string>
#include <vector>

#include "sph/particle_store.hpp"

namespace thermosph {

class VtkSeries {
 public:
  /// `dir` must exist; files are dir/<stem>_NNNNN.vtu and dir/<stem>.pvd.
  VtkSeries(std::string dir, std::string stem);
  /// Continue a series after a restart: keep the snapshots `entries` lists, remove
  /// any later ones (written after the checkpoint), rewrite the index.
  VtkSeries(std::string dir, std::string stem, std::vector<std::pair<double, std::string>> entries);
  const std::vector<std::pair<double, std::string>>& entries() const { return entries_; }

  /// Write the real particles of `p` at time t (s); rewrites the .pvd index.
  /// Point data: every allocated output field plus displacement, the full 3x3
  /// Cauchy stress sigma = -p I + S, and the von Mises stress.
  template <int D>
  void write(const ParticleStore<D>& p, double time);

  const std::string& pvd_path() const { return pvd_; }
  int snapshots() const { return static_cast<int>(entries_.size()); }

 private:
  void write_index();
  void remove_unlisted_snapshots();
  std::string dir_, stem_, pvd_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace thermosph
