#pragma once
// Software prefetch of the partners' rows a neighbour loop is about to read first.
//
// A row loop j = begin .. end over a fixed neighbour list whose partners k lie within
// `reach` rows of j (the total-Lagrangian reference lists: k <= j + reach) reads a
// partner row for the first time when it enters the window at its leading edge,
// k = j + reach. The hardware's stream prefetchers do not follow those reads: each load
// of a partner field jumps between the window's fronts (the lattice rows k ~ j, j + W,
// j + 2W in 2D) from one pair to the next, so no instruction sees a stride, and at large
// sizes the leading edge comes from memory, one miss after another. The rows behind it
// stay in cache while the window passes (at 1e6 particles about 3500 rows, ~0.5 MB of
// partner data a thread). Prefetching each field of row j + reach + ahead while the
// loop is at row j brings the leading edge in ahead of its first read.
//
// Measured (bar_wall, 2 threads, session 26, alternated with the build before, per-pass
// minima): the momentum pair pass at 999 364 particles 35.8 -> 30.3 and 37.6 -> 32.0 ns
// per particle-step, at 307 200 35.1 -> 30.9, at 4800 27.9 -> 27.9 (all in cache there).
// A prefetch changes no value. Tried in the deformation pass (x, v, V0 of the partners,
// read through the full list): no gain measured there (its sweep 34.6 ns without, 35.7
// with), so it is not used there.

#include <array>
#include <cstddef>

namespace thermosph {

/// One field of a row-major per-row array: its first row and the bytes a row takes.
struct PrefetchField {
  const void* base = nullptr;
  int row_bytes = 0;
};

/// Prefetches row j + lead of each field (lead = the list's reach plus some rows ahead),
/// for rows below `rows` (the rows the fields hold).
template <std::size_t N>
class PartnerPrefetch {
 public:
  /// How many rows past the leading edge the prefetch runs: at ~60-90 ns a row a thread
  /// (1e6 particles) 16 rows are about a microsecond, several memory latencies; 6 and 40
  /// measured the same as 16 within 1 ns (the pair pass at 1e6, 3 alternated rounds).
  static constexpr int ahead = 16;

  PartnerPrefetch(int reach, int rows, const std::array<PrefetchField, N>& fields)
      : lead_(reach + ahead), rows_(rows), fields_(fields) {}

  /// At row j: bring row j + lead of every field towards the cache (a hint; no fault,
  /// no value changed). A row longer than a cache line has its last byte fetched too.
  void operator()(int j) const {
    const int row = j + lead_;
    if (row >= rows_) return;
    for (const PrefetchField& f : fields_) {
      const char* at = static_cast<const char*>(f.base) + static_cast<std::ptrdiff_t>(row) * f.row_bytes;
      __builtin_prefetch(at);
      if (f.row_bytes > 64) __builtin_prefetch(at + f.row_bytes - 1);
    }
  }

 private:
  int lead_, rows_;
  std::array<PrefetchField, N> fields_;
};

}  // namespace thermosph
