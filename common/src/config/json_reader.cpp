#include "teleop/config/json_reader.hpp"

#include <cctype>
#include <cmath>
#include <sstream>
#include <vector>

#include "teleop/util/file_input.hpp"
#include "teleop/util/number_text.hpp"

namespace teleop::config {

using nlohmann::json;

std::string describe_json(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

bool Range::contains(double v) const noexcept {
  if (!std::isfinite(v)) return false;
  const bool lo_ok = lo_open ? v > lo : v >= lo;
  const bool hi_ok = hi_open ? v < hi : v <= hi;
  return lo_ok && hi_ok;
}

std::string Range::phrase() const {
  return std::string("a number in ") + (lo_open ? '(' : '[') + util::number_text(lo) + ", " +
         util::number_text(hi) + (hi_open ? ')' : ']');
}

void check_value(double v, Range r, const std::string& path) {
  // The value in full: 100.0000001 outside [0, 100] must not read "got 100".
  if (!r.contains(v))
    throw ConfigError(path, "expected " + r.phrase() + ", got " + util::number_text(v));
}

json parse_config_json(const std::string& text, const std::string& where) {
  // The callback sees every event with its depth: it stops a deep document before the
  // tree is built, and keeps one set of keys per open object (with the keys' path).
  struct Open {
    std::set<std::string> keys;
    std::string path;
  };
  std::vector<Open> open;
  std::string last_key;
  const json::parser_callback_t check = [&](int depth, json::parse_event_t event, json& parsed) {
    if (depth > kMaxJsonDepth)
      throw ConfigError(where, "nested deeper than " + std::to_string(kMaxJsonDepth) +
                                   " levels (objects and arrays)");
    switch (event) {
      case json::parse_event_t::object_start: {
        std::string path = open.empty() ? std::string() : open.back().path;
        if (!open.empty() && !last_key.empty()) path += (path.empty() ? "" : ".") + last_key;
        open.push_back(Open{{}, path});
        last_key.clear();
        break;
      }
      case json::parse_event_t::object_end:
        if (!open.empty()) open.pop_back();
        last_key.clear();
        break;
      case json::parse_event_t::key:
        last_key = parsed.get<std::string>();
        if (!open.empty() && !open.back().keys.insert(last_key).second) {
          const std::string& at = open.back().path;
          throw ConfigError(where, "the key \"" + (at.empty() ? "" : at + ".") + last_key +
                                       "\" appears twice in one object; keep one");
        }
        break;
      default:
        break;
    }
    return true;
  };
  try {
    return json::parse(text, check, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const json::exception& e) {  // parse_error, out_of_range (1e999)
    throw ConfigError(where, std::string("not valid JSON: ") + e.what());
  }
}

JsonObject::JsonObject(const json& j, std::string path) : j_(j), path_(std::move(path)) {
  if (!j.is_object())
    throw ConfigError(path_.empty() ? "(top level)" : path_,
                      "expected an object {...}, got " + describe_json(j));
}

std::string JsonObject::path(const char* key) const {
  return path_.empty() ? std::string(key) : path_ + "." + key;
}

bool JsonObject::has(const char* key) const {
  read_.insert(key);
  return j_.contains(key);
}

const json& JsonObject::get(const char* key) const {
  read_.insert(key);
  auto it = j_.find(key);
  if (it == j_.end()) throw ConfigError(path(key), "missing (required)");
  return *it;
}

const json& JsonObject::raw(const char* key) const { return get(key); }

JsonObject JsonObject::object(const char* key) const { return JsonObject(get(key), path(key)); }

double JsonObject::number(const char* key, Range r) const {
  const json& v = get(key);
  if (!v.is_number())
    throw ConfigError(path(key), "expected " + r.phrase() + ", got " + describe_json(v));
  const double x = v.get<double>();
  check_value(x, r, path(key));
  return x;
}

double JsonObject::number_or(const char* key, double fallback, Range r) const {
  return has(key) ? number(key, r) : fallback;
}

long JsonObject::integer(const char* key, long min_value, long max_value) const {
  const json& v = get(key);
  // Compare as double first: a value beyond long's range must not reach the cast.
  const bool integral = v.is_number_integer() ||
                        (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>());
  const double x = v.is_number() ? v.get<double>() : 0.0;
  if (!integral || x < static_cast<double>(min_value) || x > static_cast<double>(max_value))
    throw ConfigError(path(key), "expected an integer in [" + std::to_string(min_value) + ", " +
                                     std::to_string(max_value) + "], got " + describe_json(v));
  return v.is_number_integer() ? v.get<long>() : static_cast<long>(x);
}

long JsonObject::integer_or(const char* key, long fallback, long min_value, long max_value) const {
  return has(key) ? integer(key, min_value, max_value) : fallback;
}

std::string JsonObject::string(const char* key) const {
  const json& v = get(key);
  if (!v.is_string()) throw ConfigError(path(key), "expected a string, got " + describe_json(v));
  return v.get<std::string>();
}

std::string JsonObject::choice(const char* key, std::initializer_list<const char*> allowed) const {
  const json& v = get(key);
  std::string list;
  for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + "\"" + a + "\"";
  if (v.is_string())
    for (const char* a : allowed)
      if (v.get<std::string>() == a) return a;
  throw ConfigError(path(key), "expected one of " + list + ", got " + describe_json(v));
}

std::string JsonObject::choice_or(const char* key, const char* fallback,
                                  std::initializer_list<const char*> allowed) const {
  return has(key) ? choice(key, allowed) : std::string(fallback);
}

Eigen::VectorXd JsonObject::vector(const char* key, int size, Range r) const {
  const json& v = get(key);
  const std::string form = size >= 0 ? "an array of " + std::to_string(size) + " numbers"
                                     : std::string("a non-empty array of numbers");
  if (!v.is_array() || (size >= 0 && static_cast<int>(v.size()) != size) || v.empty())
    throw ConfigError(path(key), "expected " + form + ", got " + describe_json(v));
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string p = path(key) + "[" + std::to_string(i) + "]";
    if (!v[i].is_number())
      throw ConfigError(p, "expected " + r.phrase() + ", got " + describe_json(v[i]));
    out[static_cast<Eigen::Index>(i)] = v[i].get<double>();
    check_value(out[static_cast<Eigen::Index>(i)], r, p);
  }
  return out;
}

size_t JsonObject::array_size(const char* key) const {
  const json& v = get(key);
  if (!v.is_array()) throw ConfigError(path(key), "expected an array, got " + describe_json(v));
  return v.size();
}

JsonObject JsonObject::element(const char* key, size_t i) const {
  return JsonObject(get(key).at(i), path(key) + "[" + std::to_string(i) + "]");
}

void JsonObject::done() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (read_.count(it.key())) continue;
    std::string known;
    for (const std::string& k : read_) known += (known.empty() ? "" : ", ") + k;
    throw ConfigError(path(it.key().c_str()), "unknown key (known here: " + known + ")");
  }
}

void apply_override(json& j, const std::string& assignment) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set " + assignment, "expected path=value, e.g. controller.kd=4.0");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  json value;
  if (!text.empty() && text[0] == '@') {
    const std::string file = text.substr(1);
    std::string content;
    try {
      content = util::read_regular_file(file, "file", util::kMaxConfigFileBytes);
    } catch (const std::runtime_error& e) {
      throw ConfigError("--set " + key, e.what());
    }
    try {
      value = parse_config_json(content, file);
    } catch (const ConfigError& e) {
      throw ConfigError("--set " + key, file + ": " + e.message());
    }
  } else {
    // A bare word ([A-Za-z_][A-Za-z0-9_.-]*) is a string (--set controller.type=pd_d);
    // anything else is JSON.
    auto word_char = [](char c, bool first) {
      return std::isalpha(static_cast<unsigned char>(c)) || c == '_' ||
             (!first && (std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-'));
    };
    bool bare = !text.empty();
    for (size_t i = 0; i < text.size() && bare; ++i) bare = word_char(text[i], i == 0);
    const bool literal = text == "true" || text == "false" || text == "null";
    if (!literal && bare)
      value = text;
    else
      value = parse_config_json(text, "--set " + key);
  }
  json* node = &j;
  std::string walked;
  std::stringstream parts(key);
  std::string part;
  std::vector<std::string> keys;
  while (std::getline(parts, part, '.')) keys.push_back(part);
  if (keys.size() > static_cast<size_t>(kMaxJsonDepth))
    throw ConfigError("--set " + key.substr(0, 40) + "...",
                      "a path deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  for (size_t i = 0; i < keys.size(); ++i) {
    const std::string& k = keys[i];
    if (k.empty()) throw ConfigError("--set " + key, "empty path component");
    walked += (walked.empty() ? "" : ".") + k;
    const bool last = i + 1 == keys.size();
    if (node->is_array()) {
      size_t idx = 0;
      size_t used = 0;
      try {
        idx = std::stoul(k, &used);
      } catch (const std::exception&) {  // std::stoul: not a number, or out of range
        used = 0;
      }
      if (used == 0 || used != k.size())
        throw ConfigError(walked, "is an array: expected an index, got '" + k + "'");
      if (idx >= node->size())
        throw ConfigError(walked,
                          "index out of range (array of " + std::to_string(node->size()) + ")");
      node = &(*node)[idx];
    } else {
      if (node->is_null()) *node = json::object();
      if (!node->is_object())
        throw ConfigError(walked, "cannot descend into " + describe_json(*node));
      node = &(*node)[k];
    }
    if (last) *node = value;
  }
}

}  // namespace teleop::config
