#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"

// `teleop sweep`: the spec (docs/sweep.md, "The spec"), its points and its validation.
namespace teleop::tools::sweep {

inline constexpr long kMaxPoints = 1000000;     // points × controllers
inline constexpr long kMaxAxisValues = 100000;  // values of one axis (grid steps)
inline constexpr size_t kMaxAxes = 16;

/// One axis: a value for one or more configuration paths (as `--set` takes them).
struct Axis {
  std::string name;                    // the results.csv column
  std::vector<std::string> paths;      // all set to the same value
  std::vector<nlohmann::json> values;  // list, or the grid of a range
  bool is_range = false;               // random/lhs draw in [from, to] (log: in log space)
  double from = 0.0, to = 0.0;
  bool log = false;
};

/// The stability verdict's criterion (docs/sweep.md, "The verdict").
struct VerdictParams {
  double window = 5.0;           // s
  double growth = 1.05;          // peak ratio above which the error grows
  double error_limit = 3.14159;  // rad, ‖q_l − q_f‖: diverged, stop
  double velocity_limit = 50.0;  // rad/s, any joint: diverged, stop
  double floor = 1e-9;           // rad: a last-window peak below it has converged
};

struct Spec {
  std::string file;               // the spec as given
  nlohmann::json doc;             // the spec document
  std::string base_file;          // the base scenario, resolved against the spec's folder
  std::string base_dir;           // its folder: relative files of the scenario
  nlohmann::json base;            // the base scenario document
  std::vector<std::string> sets;  // fixed overrides, before the axes
  std::vector<std::string> controllers;
  std::vector<Axis> axes;
  std::string sampling = "grid";  // grid | random | lhs
  long samples = 0;               // random, lhs
  std::uint64_t seed = 1;
  VerdictParams verdict;
  std::string hash;  // of the spec and the base scenario's text: shards of one spec agree
  std::vector<std::vector<nlohmann::json>> drawn;  // random, lhs: samples × axes
  long per_controller() const;                     // grid size or samples
  long points() const { return per_controller() * static_cast<long>(controllers.size()); }
};

struct Point {
  long index = 0;
  std::string controller;
  std::vector<const nlohmann::json*> values;  // one per axis
};

/// Reads and checks the spec, then every axis value against the base scenario (before any
/// point runs). Throws config::ConfigError naming the key, the axis and the value.
Spec load_spec(const std::string& path);
/// The point with this index: controller-major, then the axes, the first slowest.
Point point_at(const Spec& spec, long index);
/// The point's scenario: the base, the spec's sets, the axes' values. Throws ConfigError.
config::Scenario point_scenario(const Spec& spec, const Point& p);
/// A value as the results.csv cell and the `--set` right-hand side.
std::string value_text(const nlohmann::json& v);

}  // namespace teleop::tools::sweep
