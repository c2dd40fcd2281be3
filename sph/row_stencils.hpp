#pragma once
// A fixed neighbour list's rows stored once per distinct row: its stencils.
//
// A total-Lagrangian body's reference lists never change, and on a lattice most rows
// have the same partners at the same row offsets (k - j) with the same kernel values, bit
// for bit: bar_wall at 999 364 particles has 1540 distinct rows of its full list (the
// largest shared by 49 042 rows; 25 distinct offset patterns). A pair loop that takes
// k = j + offset and the values from its row's stencil, a table small enough to stay in
// cache, streams two ints a row (its span) instead of the row's own entries (20 bytes
// an entry in the full list with grad W, 28 in the half list with dW/dr and W) and does
// the same arithmetic on the same values in the same order: the same bits.
//
// Rows whose values change during a run (the rigid ghost walls' image pairs, switched on
// and off) get a stencil of their own, rewritten in place by refresh_row.
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace thermosph {

class RowStencils {
 public:
  /// From rows [0, rows): row j's entries e in [begin(j), end(j)), each with its partner
  /// partner(e) and `values` doubles value(e, c), c < values. The rows listed in
  /// `own_rows` never share a stencil.
  template <class Begin, class End, class Partner, class Value>
  void build(int rows, int values, Begin&& begin, End&& end, Partner&& partner, Value&& value,
             const std::vector<int>& own_rows) {
    values_ = values;
    span_.assign(2 * static_cast<std::size_t>(rows), 0);
    count_ = 0;
    offset_.clear();
    columns_.assign(values, {});
    own_.assign(rows, 0);
    for (int j : own_rows) own_[j] = 1;
    std::unordered_map<std::string, std::pair<int, int>> seen;  // a stencil's entries
    std::string key;
    for (int j = 0; j < rows; ++j) {
      key.clear();
      for (int e = begin(j); e < end(j); ++e) {
        const int offset = partner(e) - j;
        key.append(reinterpret_cast<const char*>(&offset), sizeof offset);
        for (int c = 0; c < values; ++c) {
          const double v = value(e, c);
          key.append(reinterpret_cast<const char*>(&v), sizeof v);
        }
      }
      if (!own_[j]) {
        const auto it = seen.find(key);
        if (it != seen.end()) {
          span_[2 * j] = it->second.first;
          span_[2 * j + 1] = it->second.second;
          continue;
        }
      }
      const int first = static_cast<int>(offset_.size());
      for (int e = begin(j); e < end(j); ++e) {
        offset_.push_back(partner(e) - j);
        for (int c = 0; c < values; ++c) columns_[c].push_back(value(e, c));
      }
      span_[2 * j] = first;
      span_[2 * j + 1] = static_cast<int>(offset_.size());
      if (!own_[j]) seen.emplace(key, std::make_pair(first, span_[2 * j + 1]));
      ++count_;
    }
  }

  /// Row j's stencil (one of its own: built in own_rows) rewritten from value(e, c), its
  /// entries e = first, first + 1, ... in stencil order.
  template <class Value>
  void refresh_row(int j, int first, Value&& value) {
    require_own(j);
    const int from = span_[2 * j];
    for (int i = from; i < span_[2 * j + 1]; ++i)
      for (int c = 0; c < values_; ++c) columns_[c][i] = value(first + i - from, c);
  }

  /// Value c of entry i of row j's stencil, to rewrite (a row of its own: built in own_rows).
  double& own_value(int j, int i, int c) {
    require_own(j);
    return columns_[c][span_[2 * j] + i];
  }

  /// Distinct stencils.
  int count() const { return count_; }
  /// Per row j: its stencil's entries i in [span()[2j], span()[2j + 1]). (Through a
  /// stencil index and the stencils' starts, two dependent loads began every row:
  /// bar_wall at 4800 particles 1.5-2.0 ns per particle-step slower than the plain
  /// lists, against 0.4 with the span.)
  const int* span() const { return span_.data(); }
  /// Per entry i: the partner's row offset k - j, and its values, one array per value c
  /// (so a loop over a row's entries reads each contiguously).
  const int* offset() const { return offset_.data(); }
  const double* values(int c) const { return columns_[c].data(); }

 private:
  /// A shared stencil rewritten would change every row that shares it.
  void require_own(int j) const {
    if (!own_[j])
      throw std::logic_error("RowStencils: row " + std::to_string(j) +
                             " shares its stencil; only a row built as its own may be rewritten");
  }

  int values_ = 0;
  int count_ = 0;
  std::vector<int> span_, offset_;
  std::vector<char> own_;
  std::vector<std::vector<double>> columns_;
};

}  // namespace thermosph
