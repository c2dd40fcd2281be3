#pragma once
// Thermal-only scenes: particles stay where they are placed, no stress, no
// momentum equation, no mechanical time step; CVODE (or the chosen integrator)
// takes steps as large as accuracy allows between output times.
#include "app/runner.hpp"
#include "io/scene.hpp"
#include "thermal/conduction_problem.hpp"

namespace thermosph {

/// Particles, walls and boundary conditions of a thermal scene; throws ConfigError.
/// `temperature` receives the initial field.
void build_conduction_problem(const Scene& scene, ConductionProblem<2>& problem, std::vector<double>& temperature,
                              std::vector<int>& body_of);

/// Run a parsed thermal scene (exit codes as run_scene).
int run_thermal_scene(const Scene& scene, const RunOptions& options);

}  // namespace thermosph
