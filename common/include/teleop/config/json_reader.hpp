#pragma once

#include <Eigen/Core>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>

#include "teleop/util/error.hpp"

namespace teleop::config {

/// A configuration mistake. what() names the JSON path and the expected form, e.g.
/// "controller.fls.sets_per_input: expected an integer >= 2, got 1". Programs exit 2.
class ConfigError : public InputError {
 public:
  ConfigError(const std::string& path, const std::string& message)
      : InputError(path.empty() ? message : path + ": " + message),
        path_(path),
        message_(message) {}
  const std::string& path() const noexcept { return path_; }
  /// what() without the path in front.
  const std::string& message() const noexcept { return message_; }
  /// The same error with the file it came from in front of the message.
  ConfigError in_file(const std::string& file) const {
    return ConfigError(path_, file + ": " + what(), Prefixed{});
  }

 private:
  struct Prefixed {};
  ConfigError(const std::string& path, const std::string& full, Prefixed)
      : InputError(full), path_(path), message_(full) {}
  std::string path_;
  std::string message_;
};

/// The interval a number must lie in; its phrase ("a number in (0, 10]") is in the error.
/// Every numeric key of a configuration has one (docs/config.md, "Ranges").
struct Range {
  double lo;
  double hi;
  bool lo_open = false;  // lo itself excluded
  bool hi_open = false;  // hi itself excluded
  bool contains(double v) const noexcept;
  std::string phrase() const;
};
/// [lo, hi]
constexpr Range in(double lo, double hi) { return Range{lo, hi, false, false}; }
/// (lo, hi]
constexpr Range above(double lo, double hi) { return Range{lo, hi, true, false}; }
/// [0, 1]: a probability.
inline constexpr Range kUnit{0.0, 1.0, false, false};
/// [0, 1)
inline constexpr Range kUnitOpen{0.0, 1.0, false, true};

/// The deepest nesting a configuration may have (objects and arrays), and so the depth at
/// which parsing stops: far beyond any real scenario, far below a stack overflow.
inline constexpr int kMaxJsonDepth = 64;

/// Parses configuration JSON (comments allowed) from text. Rejects nesting deeper than
/// kMaxJsonDepth and a key that appears twice in one object (no silent "last one wins").
/// Throws ConfigError at `where` (the file, or "--set key").
nlohmann::json parse_config_json(const std::string& text, const std::string& where);

/// Strict, path-aware reading of one JSON object: every key must be read (or the object's
/// done() reports the unknown ones), every value has the expected type and range.
class JsonObject {
 public:
  JsonObject(const nlohmann::json& j, std::string path);

  bool has(const char* key) const;
  JsonObject object(const char* key) const;
  double number(const char* key, Range r) const;
  double number_or(const char* key, double fallback, Range r) const;
  /// An integer in [min_value, max_value] (the range is in the error).
  long integer(const char* key, long min_value, long max_value) const;
  long integer_or(const char* key, long fallback, long min_value, long max_value) const;
  /// A string from `allowed` (listed in the error).
  std::string choice(const char* key, std::initializer_list<const char*> allowed) const;
  std::string choice_or(const char* key, const char* fallback,
                        std::initializer_list<const char*> allowed) const;
  std::string string(const char* key) const;
  /// An array of numbers, of length `size` (any length ≥ 1 when size < 0).
  Eigen::VectorXd vector(const char* key, int size, Range r) const;
  const nlohmann::json& raw(const char* key) const;
  /// Array elements as objects (for lists of terms).
  size_t array_size(const char* key) const;
  JsonObject element(const char* key, size_t i) const;

  /// Throws for keys that were never read: unknown keys are errors.
  void done() const;
  std::string path(const char* key) const;

 private:
  const nlohmann::json& get(const char* key) const;
  const nlohmann::json& j_;
  std::string path_;
  mutable std::set<std::string> read_;
};

std::string describe_json(const nlohmann::json& v);
void check_value(double v, Range r, const std::string& path);

/// Applies one `--set path=value` override to j. Paths are dotted keys with array indices
/// as numbers (delay.forward.terms.0.amplitude). The value is JSON; a bare word such as
/// pd_d is taken as a string; a value starting with '@' is the JSON content of that file
/// (a regular file of at most util::kMaxConfigFileBytes, read by parse_config_json).
/// Missing objects along the path are created (the schema check then rejects unknown keys).
void apply_override(nlohmann::json& j, const std::string& assignment);

}  // namespace teleop::config
