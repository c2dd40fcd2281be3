// A fixed list's rows stored once per distinct row (sph/row_stencils.hpp): rows share a
// stencil only when their row offsets and values agree bit for bit, every row reads back
// exactly its own entries, and a row of its own is rewritten alone.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "sph/row_stencils.hpp"

namespace thermosph {
namespace {

// A toy list: per row, partners and two values per entry.
struct ToyList {
  std::vector<int> start{0}, partner;
  std::vector<double> a, b;
  void add_row(int j, const std::vector<int>& offsets, const std::vector<double>& va, const std::vector<double>& vb) {
    for (std::size_t i = 0; i < offsets.size(); ++i) {
      partner.push_back(j + offsets[i]);
      a.push_back(va[i]);
      b.push_back(vb[i]);
    }
    start.push_back(static_cast<int>(partner.size()));
  }
  double value(int e, int c) const { return c == 0 ? a[e] : b[e]; }
};

RowStencils build(const ToyList& list, const std::vector<int>& own) {
  RowStencils stencils;
  stencils.build(
      static_cast<int>(list.start.size()) - 1, 2, [&](int j) { return list.start[j]; },
      [&](int j) { return list.start[j + 1]; }, [&](int e) { return list.partner[e]; },
      [&](int e, int c) { return list.value(e, c); }, own);
  return stencils;
}

// Row j's stencil entries are its list entries, in order, bit for bit.
void expect_rows_read_back(const ToyList& list, const RowStencils& stencils) {
  const int rows = static_cast<int>(list.start.size()) - 1;
  for (int j = 0; j < rows; ++j) {
    const int first = stencils.span()[2 * j], last = stencils.span()[2 * j + 1];
    ASSERT_EQ(last - first, list.start[j + 1] - list.start[j]) << "row " << j;
    for (int i = first; i < last; ++i) {
      const int e = list.start[j] + i - first;
      EXPECT_EQ(j + stencils.offset()[i], list.partner[e]) << "row " << j;
      EXPECT_EQ(stencils.values(0)[i], list.a[e]) << "row " << j;
      EXPECT_EQ(stencils.values(1)[i], list.b[e]) << "row " << j;
    }
  }
}

TEST(RowStencils, RowsShareAStencilOnlyWhenTheirEntriesAgreeBitForBit) {
  const std::vector<int> offsets{-1, 1, 3};
  const std::vector<double> a{0.25, -0.5, 1.0 / 3.0}, b{2.0, 3.0, -4.0};
  std::vector<double> a_ulp = a;
  a_ulp[2] = std::nextafter(a[2], 1.0);  // one bit apart
  ToyList list;
  list.add_row(0, offsets, a, b);
  list.add_row(1, offsets, a_ulp, b);  // a value one ulp away
  list.add_row(2, offsets, a, b);
  list.add_row(3, {-1, 1, 2}, a, b);  // another partner
  list.add_row(4, offsets, a, b);
  list.add_row(5, offsets, a, b);  // its own (below)
  list.add_row(6, {}, {}, {});     // no partners
  list.add_row(7, {}, {}, {});
  const RowStencils stencils = build(list, {5});
  const int* span = stencils.span();
  const auto same = [&](int j, int k) { return span[2 * j] == span[2 * k] && span[2 * j + 1] == span[2 * k + 1]; };
  EXPECT_TRUE(same(0, 2));
  EXPECT_TRUE(same(0, 4));
  EXPECT_FALSE(same(0, 1));
  EXPECT_FALSE(same(0, 3));
  EXPECT_FALSE(same(0, 5));
  EXPECT_TRUE(same(6, 7));
  EXPECT_EQ(stencils.count(), 5);  // rows 0 2 4, 1, 3, 5, 6 7
  expect_rows_read_back(list, stencils);
}

TEST(RowStencils, ARowOfItsOwnIsRewrittenAlone) {
  const std::vector<int> offsets{-2, 2};
  ToyList list;
  for (int j = 0; j < 4; ++j) list.add_row(j, offsets, {1.0, -1.0}, {0.5, 0.5});
  RowStencils stencils = build(list, {1, 3});
  EXPECT_EQ(stencils.count(), 3);  // rows 0 2, 1, 3
  // Row 1's values switched off, as a released wall contact's pairs are.
  list.a[2] = list.a[3] = list.b[2] = list.b[3] = 0.0;
  stencils.refresh_row(1, list.start[1], [&](int e, int c) { return list.value(e, c); });
  expect_rows_read_back(list, stencils);
  EXPECT_EQ(stencils.values(0)[stencils.span()[2 * 3]], 1.0);  // row 3 kept its own
  // A shared row is refused: rewriting it would rewrite row 2's too.
  EXPECT_THROW(stencils.refresh_row(0, list.start[0], [&](int e, int c) { return list.value(e, c); }),
               std::logic_error);
  EXPECT_THROW(stencils.own_value(2, 0, 0), std::logic_error);
}

}  // namespace
}  // namespace thermosph
