#pragma once
// The fields every summary.json starts with, whatever the physics.
#include <nlohmann/json.hpp>
#include <string>

#include "app/runner.hpp"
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

}  // namespace thermosph
