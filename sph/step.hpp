#pragma once
// A step of the time loop: a name, the fields it reads and writes, and the work.
// The time loop is the ordered list of steps a scene assembled; `validate_plan`
// checks at setup that every field a step reads exists and is produced, either by
// the initial conditions or by some step of the plan.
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
};

/// Throws std::logic_error naming the step and the field if a read field is never
/// produced or was not allocated.
template <class State, class HasField>
void validate_plan(const std::vector<Step<State>>& plan, const std::set<Field>& initial, HasField&& allocated) {
  std::set<Field> produced = initial;
  for (const auto& s : plan) produced.insert(s.writes.begin(), s.writes.end());
  for (const auto& s : plan) {
    for (Field f : s.reads) {
      if (!produced.count(f))
        throw std::logic_error("plan: step '" + s.name + "' reads '" + std::string(field_info(f).vtk_name) +
                               "' which no step writes and the initial state does not set");
      if (!allocated(f))
        throw std::logic_error("plan: step '" + s.name + "' reads unallocated field '" +
                               std::string(field_info(f).vtk_name) + "'");
    }
    for (Field f : s.writes)
      if (!allocated(f))
        throw std::logic_error("plan: step '" + s.name + "' writes unallocated field '" +
                               std::string(field_info(f).vtk_name) + "'");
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
    out << "]\n";
  }
  return out.str();
}

}  // namespace thermosph
