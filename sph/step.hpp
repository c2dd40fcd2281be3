#pragma once
// A step of the time loop: a name, the fields it reads and writes, and the work.
// The time loop is the ordered list of steps a scene assembled; `validate_plan`
// checks at setup that every field a step reads exists and is written before it is
// read, by the initial conditions or by an earlier step. A step that permutes or
// resizes the particle store says so (`reorders`), so the plan shows where row
// indices held outside the store become stale.
//
// Row-local steps (each row's work reads and writes that row's fields only: a kick, the
// stress update, the time step's min) say so by a sweep in place of a bare `run`, and
// `fuse_row_steps` runs a sequence of them as one pass over the rows, chunk by chunk, so
// that a row's fields come from memory once for the whole sequence instead of once per
// step (at 1e6 particles each step's rows are DRAM traffic; at 4800 they sit in cache).
#include <algorithm>
#include <array>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sph/fields.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

/// One time step's work of a row-local step, prepared (pointers, constants, dt) before
/// the sweep: work(begin, end) updates rows [begin, end) of [0, rows) and returns the least
/// of a per-row number over them (the stable time step, a failed row's index, ...; +inf
/// where the step has none). It must not throw (it runs on the team: a failure is a
/// number the step's finish reports), and reads and writes only rows [begin, end) (but
/// the fields its step declares as Step::neighbour_reads, which it reads from any row).
struct RowSweep {
  int rows = 0;
  int threshold = 0;  ///< rows above which the sweep runs on the team (sph/parallel.hpp)
  std::function<double(int begin, int end)> work;
};

/// The least of work(begin, end) over the team's blocks of [0, rows) (parallel_min).
inline double sweep_least(const RowSweep& sweep) { return parallel_min(sweep.rows, sweep.threshold, sweep.work); }

template <class State>
struct Step {
  std::string name;
  std::vector<Field> reads;
  std::vector<Field> writes;
  std::function<void(State&)> run;
  bool reorders = false;  ///< may permute or resize the store's rows (neighbour rebuilds)
  /// Set for a row-local step (`row_step`): its sweep of one time step, prepared from the
  /// state before any row of it runs, and its finish, run serially after every row with
  /// the least over all rows (setting dt, throwing on a failure, ...). Neither may depend
  /// on what the finish of an earlier step fused with it changes (fuse_row_steps prepares
  /// every part before the first row runs and finishes them in order after the last).
  std::function<RowSweep(State&)> sweep{};
  std::function<void(State&, double least)> finish{};
  /// A row-local step's fields read from other rows than its own (its partners' positions
  /// in a sum over neighbours; every other access is to its own rows). No step of the
  /// same sweep may write them (fuse_row_steps starts a new sweep there): a chunk would
  /// see partners some steps ahead of it or behind.
  std::vector<Field> neighbour_reads{};
  /// A fused sweep's parts, in order (fuse_row_steps; describe_plan lists them).
  std::vector<Step> parts{};
};

/// A row-local step: run = its sweep over the team's blocks, then its finish.
/// `neighbour_reads`: the fields it reads from rows other than its own (Step::neighbour_reads).
template <class State>
Step<State> row_step(std::string name, std::vector<Field> reads, std::vector<Field> writes,
                     std::function<RowSweep(State&)> sweep, std::function<void(State&, double)> finish = nullptr,
                     std::vector<Field> neighbour_reads = {}) {
  Step<State> step{std::move(name), std::move(reads), std::move(writes), nullptr};
  step.neighbour_reads = std::move(neighbour_reads);
  step.run = [sweep, finish](State& s) {
    const double least = sweep_least(sweep(s));
    if (finish) finish(s, least);
  };
  step.sweep = std::move(sweep);
  step.finish = std::move(finish);
  return step;
}

namespace detail {
/// Consecutive row-local steps as one: each thread's block of rows in chunks of
/// `chunk`, every part's work on a chunk before the next chunk (so the chunk's rows stay
/// in the core's cache from one part to the next), then the parts' finishes in order.
/// Each part sees every row of the chunk already through the parts before it, as in the
/// unfused plan; a part's rows are the same rows updated by the same code, so the result
/// is the unfused plan's, bit for bit (tests/unit/test_step.cpp; for the shipped cases
/// tests/verification/test_fast_paths.cpp, FastPaths.FusedRowSteps*).
template <class State>
Step<State> fused_row_step(std::vector<Step<State>> parts, int chunk) {
  constexpr int max_parts = 8;
  if (parts.empty() || static_cast<int>(parts.size()) > max_parts)
    throw std::logic_error("fuse_row_steps: a sweep takes 1 to 8 steps");
  Step<State> fused;
  fused.parts = parts;  // (for describe_plan)
  fused.name = "one sweep of the rows:";
  for (std::size_t i = 0; i < parts.size(); ++i) fused.name += (i ? " | " : " ") + parts[i].name;
  for (const auto& part : parts) {
    for (Field f : part.reads)
      if (std::find(fused.reads.begin(), fused.reads.end(), f) == fused.reads.end()) fused.reads.push_back(f);
    for (Field f : part.writes)
      if (std::find(fused.writes.begin(), fused.writes.end(), f) == fused.writes.end()) fused.writes.push_back(f);
  }
  fused.run = [parts = std::move(parts), chunk](State& s) {
    const int count = static_cast<int>(parts.size());
    std::array<RowSweep, max_parts> sweeps;
    int threshold = std::numeric_limits<int>::max();
    for (int i = 0; i < count; ++i) {
      sweeps[i] = parts[i].sweep(s);
      threshold = std::min(threshold, sweeps[i].threshold);
      if (sweeps[i].rows != sweeps[0].rows)
        throw std::logic_error("fuse_row_steps: step '" + parts[i].name + "' sweeps " + std::to_string(sweeps[i].rows) +
                               " rows, '" + parts[0].name + "' " + std::to_string(sweeps[0].rows));
    }
    struct alignas(64) Least {
      std::array<double, max_parts> value;
    };
    // A block's least per part: its first chunk's, then std::min with each later chunk's
    // (as parallel_min combines blocks).
    const auto sweep_block = [&](int begin, int end, Least& least) {
      int first = begin;
      do {  // an empty block: one empty chunk, as parallel_min's empty block
        const int last = std::min(end, first + chunk);
        for (int i = 0; i < count; ++i) {
          const double value = sweeps[i].work(first, last);
          least.value[i] = first == begin ? value : std::min(least.value[i], value);
        }
        first = last;
      } while (first < end);
    };
    const int n = sweeps[0].rows;
    ThreadTeam& team = ThreadTeam::get();
    thread_local std::vector<Least> caller_parts;  // no allocation per call
    std::vector<Least>& blocks = caller_parts;     // (the caller's, in the task)
    if (n <= threshold || team.size() == 1) {
      blocks.resize(1);
      sweep_block(0, n, blocks[0]);
    } else {
      blocks.resize(team.size());
      team.run([&](int t, int size) {
        const auto [begin, end] = ThreadTeam::block(n, t, size);
        sweep_block(begin, end, blocks[t]);
      });
    }
    for (int i = 0; i < count; ++i) {
      double least = blocks[0].value[i];
      for (std::size_t t = 1; t < blocks.size(); ++t) least = std::min(least, blocks[t].value[i]);
      if (parts[i].finish) parts[i].finish(s, least);
    }
  };
  return fused;
}

/// Whether `next` may join a sweep of `run`'s steps: no field one reads from other rows
/// is written by another (nor by itself: a step that writes what it reads from its
/// partners is no row-local step).
template <class State>
bool may_join(const std::vector<const Step<State>*>& run, const Step<State>& next) {
  const auto writes = [](const Step<State>& s, Field f) {
    return std::find(s.writes.begin(), s.writes.end(), f) != s.writes.end();
  };
  for (Field f : next.neighbour_reads) {
    if (writes(next, f)) return false;
    for (const Step<State>* s : run)
      if (writes(*s, f)) return false;
  }
  for (const Step<State>* s : run)
    for (Field f : s->neighbour_reads)
      if (writes(next, f)) return false;
  return true;
}
}  // namespace detail

/// The plan with every run of two or more consecutive row-local steps (at most 8 at a
/// time, and none writing what another reads from its partners: Step::neighbour_reads)
/// replaced by one step that sweeps the rows once (detail::fused_row_step); the other
/// steps as they were. Call after the plan is complete and validated (a step inserted
/// between two row-local steps later would run after both).
/// `chunk`: rows per chunk, 1024 by default. bar_wall's sweeps touch under 1 kB of a row,
/// lists included, so a chunk stays in the core's 1 MB L2; each part's loop starts its
/// dozen field streams again at every chunk. bar_wall's first sweep, 2 threads, 6
/// alternated runs (session 26): at 999 364 particles 32.8-35.6 ns per particle-step with
/// 256-row chunks against 30.2-33.3 with 1024 (32 and 64 rows slower still, 2048 no
/// better); at 4800 and 307 200 the same within 1 ns.
template <class State>
std::vector<Step<State>> fuse_row_steps(std::vector<Step<State>> plan, int chunk = 1024) {
  if (chunk < 1) throw std::logic_error("fuse_row_steps: chunk must be >= 1");
  std::vector<Step<State>> fused;
  for (std::size_t i = 0; i < plan.size();) {
    std::size_t end = i;
    std::vector<const Step<State>*> run;
    while (end < plan.size() && plan[end].sweep && end - i < 8 && detail::may_join(run, plan[end]))
      run.push_back(&plan[end++]);
    if (end - i >= 2) {
      fused.push_back(detail::fused_row_step(
          std::vector<Step<State>>(std::make_move_iterator(plan.begin() + static_cast<long>(i)),
                                   std::make_move_iterator(plan.begin() + static_cast<long>(end))),
          chunk));
      i = end;
    } else {
      fused.push_back(std::move(plan[i]));
      ++i;
    }
  }
  return fused;
}

/// Throws std::logic_error naming the step and the field if a step reads a field
/// that is neither set by the initial conditions nor written by an earlier step of
/// the plan (written before read, in plan order: the first pass through the loop
/// must already be well defined), or touches a field that was never allocated.
template <class State, class HasField>
void validate_plan(const std::vector<Step<State>>& plan, const std::set<Field>& initial, HasField&& allocated) {
  std::set<Field> produced = initial;
  for (const auto& s : plan) {
    for (Field f : s.reads) {
      if (!produced.count(f))
        throw std::logic_error("plan: step '" + s.name + "' reads '" + std::string(field_info(f).vtk_name) +
                               "' before any earlier step writes it, and the initial state does not set it");
      if (!allocated(f))
        throw std::logic_error("plan: step '" + s.name + "' reads unallocated field '" +
                               std::string(field_info(f).vtk_name) + "'");
    }
    for (Field f : s.writes)
      if (!allocated(f))
        throw std::logic_error("plan: step '" + s.name + "' writes unallocated field '" +
                               std::string(field_info(f).vtk_name) + "'");
    produced.insert(s.writes.begin(), s.writes.end());
  }
}

/// Human-readable plan, one step per line with its fields (a fused sweep: one line per part).
template <class State>
std::string describe_plan(const std::vector<Step<State>>& plan) {
  std::ostringstream out;
  const auto fields = [&](const Step<State>& s) {
    out << "  [reads:";
    for (Field f : s.reads) out << ' ' << field_info(f).vtk_name;
    out << " | writes:";
    for (Field f : s.writes) out << ' ' << field_info(f).vtk_name;
    out << "]" << (s.reorders ? "  (may reorder/resize rows)" : "") << "\n";
  };
  int i = 1;
  for (const auto& s : plan) {
    if (s.parts.empty()) {
      out << "  " << i++ << ". " << s.name;
      fields(s);
      continue;
    }
    out << "  " << i++ << ". one sweep of the rows, chunk by chunk (row-local steps fused):\n";
    for (std::size_t k = 0; k < s.parts.size(); ++k) {
      out << "     " << static_cast<char>('a' + k) << ". " << s.parts[k].name;
      fields(s.parts[k]);
    }
  }
  return out.str();
}

}  // namespace thermosph
