#pragma once
// A step of the time loop: a name, the fields it reads and writes, and the work.
// The time loop is the ordered list of steps a scene assembled; `validate_plan`
// checks at setup that every field a step reads exists and is written before it is
// read, by the initial conditions or by an earlier step. A step that permutes or
// resizes the particle store says so (`reorders`), so the plan shows where row
// indices held outside the store become stale.
#include <functional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "sph/fields.hpp"

namespace thermosph {

template <class State>
struct Step {
  std::string name;
  std::vector<Field> reads;
  std::vector<Field> writes;
  std::function<void(State&)> run;
  bool reorders = false;  ///< may permute or resize the store's rows (neighbour rebuilds)
};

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

/// Human-readable plan, one step per line with its fields.
template <class State>
std::string describe_plan(const std::vector<Step<State>>& plan) {
  std::ostringstream out;
  int i = 1;
  for (const auto& s : plan) {
    out << "  " << i++ << ". " << s.name << "  [reads:";
    for (Field f : s.reads) out << ' ' << field_info(f).vtk_name;
    out << " | writes:";
    for (Field f : s.writes) out << ' ' << field_info(f).vtk_name;
    out << "]" << (s.reorders ? "  (may reorder/resize rows)" : "") << "\n";
  }
  return out.str();
}

}  // namespace thermosph
