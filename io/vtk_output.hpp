#pragma once
// ParaView output: one binary (appended raw), LZ4-compressed VTK XML unstructured grid (.vtu)
// of vertex cells per snapshot, and a .pvd collection indexing them by time.
// Both are written atomically. VTK stays out of this header.
//
// An axisymmetric (r, z) run can add a revolved view (output.revolved_copies = N): each
// snapshot also as <stem>_revolved_NNNNN.vtu, every ring drawn as N points around the
// y axis at theta_k = 2 pi k / N, at (r cos theta, z, r sin theta), indexed by
// <stem>_revolved.pvd. Its vectors (v_r, v_z) become (v_r cos theta, v_z, v_r sin theta),
// its stress tensors Q sigma Q^T with Q = [e_r e_z e_theta] (the (r, z) tensor's third
// axis is the hoop direction); scalars are the ring's (ring_mass is the whole ring's).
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

  /// Write the real particles of `p` at time t (s), then the .pvd index (unless the
  /// index is deferred: see set_index_deferred).
  /// Point data: every allocated output field plus displacement, the full 3x3
  /// Cauchy stress sigma = -p I + S, and the von Mises stress.
  template <int D>
  void write(const ParticleStore<D>& p, double time);

  /// Deferred: write() leaves the .pvd index to flush(), which the caller runs on its own
  /// schedule (the runner: with its tables, at most once a second and at the end). Each
  /// rewrite replaces the file (atomically), and on ext4 a rename over an existing file
  /// flushes the new one to disk (perf: renames 6% of a run writing every 0.05 us). The
  /// snapshots the index does not list yet are complete files. Default: not deferred.
  void set_index_deferred(bool deferred) { index_deferred_ = deferred; }
  /// Write the index if a snapshot is missing from it.
  void flush();

  /// Also write the revolved view of each (r, z) snapshot, `copies` points per ring
  /// (0: none). For 2D stores of an axisymmetric run only; set before the first write.
  void set_revolved_copies(int copies);

  const std::string& pvd_path() const { return pvd_; }
  /// The revolved view's index, or "" when there is none.
  std::string revolved_pvd_path() const { return revolved_copies_ > 0 ? dir_ + "/" + stem_ + "_revolved.pvd" : ""; }
  int snapshots() const { return static_cast<int>(entries_.size()); }

 private:
  void write_index();
  void remove_unlisted_snapshots();
  std::string revolved_name(const std::string& name) const;
  std::string dir_, stem_, pvd_;
  int revolved_copies_ = 0;
  std::vector<std::pair<double, std::string>> entries_;
  bool index_deferred_ = false;
  bool index_stale_ = false;
};

}  // namespace thermosph
