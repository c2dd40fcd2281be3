#pragma once
// Turns a parsed scene into the initial mechanics state: particles on each body's
// lattice (cell centres), masses rho0 dx dy, h = h_factor (dx dy)^(1/2), probes.
#include "io/scene.hpp"
#include "mechanics/state.hpp"

namespace thermosph {

/// Fill `s` from `scene` (fields allocated for the scene's options).
void build_mechanics_state(const Scene& scene, MechanicsState<2>& s);

/// Particle id of each probe (nearest particle of its body at t = 0).
std::vector<int> locate_probes(const Scene& scene, const MechanicsState<2>& s);

}  // namespace thermosph
