#pragma once
// The fields every summary.json starts with, whatever the physics.
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "app/runner.hpp"
#include "io/atomic_file.hpp"
#include "io/scene.hpp"
#include "thermosph_version.hpp"

namespace thermosph {

inline nlohmann::json summary_header(const Scene& scene, const RunOptions& opt, const std::string& status,
                                     const std::string& message, const std::string& model) {
  nlohmann::json s;
  s["thermosph_version"] = THERMOSPH_VERSION;
  s["scene"] = scene.name;
  s["scene_file"] = scene.file;
  s["overrides"] = opt.overrides;
  s["status"] = status;
  if (!message.empty()) s["message"] = message;
  s["model"] = model;
  return s;
}

/// A heat solver's settings and statistics, the same block for every physics.
inline nlohmann::json solver_summary(const HeatSolverOptions& o, const HeatSolverStats& st) {
  return {{"name", heat_solver_name(o)},
          {"preconditioner", o.preconditioner == HeatPreconditioner::Amg      ? "amg"
                             : o.preconditioner == HeatPreconditioner::Jacobi ? "jacobi"
                                                                              : "none"},
          {"relative_tolerance", o.relative_tolerance},
          {"absolute_tolerance_K", o.absolute_tolerance},
          {"max_order", o.max_order},
          {"steps", st.steps},
          {"rhs_evaluations", st.rhs_evaluations},
          {"jacobian_evaluations", st.jacobian_evaluations},
          {"linear_solver_setups", st.linear_setups},
          {"nonlinear_iterations", st.nonlinear_iterations},
          {"linear_iterations", st.linear_iterations},
          {"error_test_failures", st.error_test_failures},
          {"nonlinear_convergence_failures", st.nonlinear_convergence_failures},
          {"linear_convergence_failures", st.linear_convergence_failures},
          {"reinitialisations", st.reinitialisations},
          {"symbolic_analyses", st.symbolic_analyses},
          {"factorisations", st.factorisations},
          {"factorisation_seconds", st.factorisation_seconds},
          {"last_step_s", st.last_step}};
}

/// Write summary.json; if that fails (a full disk), try a minimal one with the
/// status and the reason, and say so. Returns false if even that failed.
inline bool write_summary(const std::string& dir, const nlohmann::json& summary) {
  try {
    write_file_atomic(dir + "/summary.json", summary.dump(2) + "\n");
    return true;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    try {
      nlohmann::json minimal;
      for (const char* key : {"thermosph_version", "scene", "status", "message"})
        if (summary.contains(key)) minimal[key] = summary[key];
      minimal["summary_error"] = e.what();
      write_file_atomic(dir + "/summary.json", minimal.dump(2) + "\n");
      std::cerr << "a minimal summary.json (status and reason) was written instead\n";
    } catch (const std::exception& e2) {
      std::cerr << "error: summary.json could not be written either: " << e2.what() << "\n";
    }
    return false;
  }
}

}  // namespace thermosph
