#pragma once
// Thermal-only scenes: particles stay where they are placed, no stress, no
// momentum equation, no mechanical time step; CVODE (or the chosen integrator)
// takes steps as large as accuracy allows between output times.
#include "app/runner.hpp"
#include "io/scene.hpp"

namespace thermosph {

/// Run a parsed thermal scene (exit codes as run_scene).
int run_thermal_scene(const Scene& scene, const RunOptions& options);

}  // namespace thermosph
