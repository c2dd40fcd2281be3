#pragma once
// A parsed scene: plain data, validated, with the source line of every block so
// later checks (overlapping bodies, probes) can still point at the file.
#include <array>
#include <string>
#include <vector>

#include "mechanics/material.hpp"
#include "mechanics/options.hpp"

namespace thermosph {

/// A rectangular block of particles on a regular lattice (cell centres).
struct BodySpec {
  std::string name;
  int material = 0;                   ///< index into Scene::materials
  std::array<double, 2> min{};        ///< lower-left corner, m
  std::array<double, 2> size{};       ///< extent, m
  std::array<int, 2> cells{};         ///< particles per axis at resolution 1
  std::array<double, 2> velocity{};   ///< initial velocity, m/s
  int line = 0;                       ///< where [[body]] starts
};

/// A tracked particle: the one of `body` nearest `position` at t = 0.
struct ProbeSpec {
  std::string name;
  int body = 0;
  std::array<double, 2> position{};  ///< m
  int line = 0;
};

struct OutputSpec {
  double interval = 0.0;         ///< VTK snapshot interval, s (0: 20 snapshots)
  double history_interval = 0.0; ///< history.csv / energy.csv interval, s (0: every 10 steps)
  bool vtk = true;
};

struct Scene {
  std::string file;
  std::string name;
  std::string description;
  int dimension = 2;
  double end_time = 0.0;   ///< s
  double resolution = 1.0; ///< multiplies every body's cells per axis
  long max_steps = 10'000'000;
  MechanicsOptions mechanics;
  std::vector<Material> materials;
  std::vector<BodySpec> bodies;
  std::vector<Wall<2>> walls;
  std::vector<ProbeSpec> probes;
  OutputSpec output;
};

/// Parse and validate a scene file. `overrides` are "dotted.key=value" strings
/// (from --set) applied before validation. Throws ConfigError (file, line, key,
/// value, accepted range) on any problem.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same, from TOML text (tests); `name` stands in for the file name in messages.
Scene parse_scene(const std::string& text, const std::string& name, const std::vector<std::string>& overrides = {});

}  // namespace thermosph
