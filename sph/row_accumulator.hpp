#pragma once
// Per-row sums of a half-list pair pass, filled by several threads without atomics and
// reproducible for a given thread count.
//
// The rows are split into one contiguous block per thread (block_of). In a half list a
// pair (j, k > j) adds to row j, which the thread owns, and to row k, which it owns too
// unless k lies past its block (a later thread's row: at a block boundary, or where a
// space-filling order jumps). The thread adds directly into the rows of its own block
// and writes a contribution to a later block's row into its own overflow list; after
// the parallel loop, add_overflow() adds the lists in thread order, then row order. So
// each row's sum is its owner's direct terms in pair order, then the overflow of the
// threads before it in thread order: fixed by the thread count, never by scheduling.
//
// The sums hold one block of `stride` doubles per row (rows x stride, not threads x
// rows x stride): no per-thread copy of every row to clear and reduce each pass.
#include <algorithm>
#include <cassert>
#include <cstddef>
#include <vector>

#include "sph/thread_team.hpp"

namespace thermosph {

class RowAccumulator {
 public:
  struct Block {
    int begin, end;
  };

  /// Thread t's rows of `rows` split over `team` threads, in order: the team's partition
  /// (ThreadTeam::block), the one every other pass uses.
  static Block block_of(int rows, int t, int team) {
    const auto [begin, end] = ThreadTeam::block(rows, t, team);
    return {begin, end};
  }

  /// Before a parallel region of at most `threads` threads: room for `rows` x `stride`
  /// sums (each thread zeroes its own block in begin_block) and empty overflow lists.
  void prepare(int rows, int stride, int threads) {
    rows_ = rows;
    stride_ = stride;
    team_ = 1;
    if (sums_.size() < static_cast<std::size_t>(rows) * stride) sums_.resize(static_cast<std::size_t>(rows) * stride);
    if (static_cast<int>(overflow_.size()) < threads) overflow_.resize(threads);
    for (auto& o : overflow_) {
      o.rows.clear();
      o.values.clear();
    }
  }

  /// Inside the region, thread t of `team`: its block, zeroed.
  Block begin_block(int t, int team) {
    const Block b = claim_block(t, team);
    std::fill(sums_.data() + static_cast<std::size_t>(b.begin) * stride_,
              sums_.data() + static_cast<std::size_t>(b.end) * stride_, 0.0);
    return b;
  }

  /// Inside the region, thread t of `team`: its block, not zeroed (the pass zeroes each
  /// row before its first term lands: RowAccumulator's rows are then its own to clear).
  Block claim_block(int t, int team) {
    if (t == 0) team_ = team;
    return block_of(rows_, t, team);
  }

  /// Doubles per row of the last prepare().
  int stride() const { return stride_; }

  /// Row j's sums (j in the calling thread's block, or after the region).
  double* row(int j) { return sums_.data() + static_cast<std::size_t>(j) * stride_; }
  const double* row(int j) const { return sums_.data() + static_cast<std::size_t>(j) * stride_; }

  /// Thread t's view of its block for a pass with `Stride` doubles per row (the
  /// prepare()'s stride): the hot loop's row pointers from a base held in a register.
  template <int Stride>
  struct View {
    double* base;
    int end;
    RowAccumulator* owner;
    int t;
    /// Row j of the thread's own block.
    double* row(int j) const { return base + static_cast<std::size_t>(j) * Stride; }
    /// Where a contribution to row k > j goes: the row itself inside the block,
    /// otherwise a fresh zeroed slot of the thread's overflow list (valid until its next call).
    double* target(int k) const { return k < end ? row(k) : owner->overflow_slot(t, k); }
  };
  template <int Stride>
  View<Stride> view(int t, const Block& b) {
    assert(Stride == stride_);
    return {sums_.data(), b.end, this, t};
  }

  /// After the region: the overflow lists into the rows, in thread order.
  void add_overflow() {
    for (int t = 0; t < team_; ++t) {
      const Overflow& o = overflow_[t];
      for (std::size_t i = 0; i < o.rows.size(); ++i) {
        double* out = row(o.rows[i]);
        const double* in = o.values.data() + i * stride_;
        for (int a = 0; a < stride_; ++a) out[a] += in[a];
      }
    }
  }

  /// Contributions that went to a later thread's row in the last pass (a measure of how
  /// well the row order keeps pairs within blocks).
  std::size_t overflow_count() const {
    std::size_t count = 0;
    for (int t = 0; t < team_; ++t) count += overflow_[t].rows.size();
    return count;
  }

 private:
  struct Overflow {
    std::vector<int> rows;
    std::vector<double> values;
  };

  [[gnu::noinline, gnu::cold]] double* overflow_slot(int t, int k) {
    Overflow& o = overflow_[t];
    o.rows.push_back(k);
    o.values.resize(o.values.size() + stride_, 0.0);
    return o.values.data() + o.values.size() - stride_;
  }

  std::vector<double> sums_;
  std::vector<Overflow> overflow_;
  int rows_ = 0, stride_ = 0, team_ = 1;
};

}  // namespace thermosph
