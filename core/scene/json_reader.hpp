#pragma once
// Typed, range-checked reads from a JSON scene that name the key path in every error.

#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "core/math.hpp"
#include "core/scene/scene.hpp"

namespace pec::json_read {

using nlohmann::json;

// An interval of allowed values, printed in errors as e.g. "(0, inf)" or "[0, 1]".
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true, hi_open = true;
  bool contains(double v) const;
  std::string text() const;
};
Range any();
Range positive();      // (0, inf)
Range non_negative();  // [0, inf)
Range closed(double lo, double hi);
Range open(double lo, double hi);
Range open_closed(double lo, double hi);  // (lo, hi]
Range closed_open(double lo, double hi);  // [lo, hi)

std::string key_path(const std::string& parent, const std::string& key);
std::string index_path(const std::string& parent, std::size_t i);
std::string type_name(const json& j);
// A number for a message: shortest form (1e+308, not 308 digits), "inf" for infinity.
std::string number_text(double v);

// Throws SceneError unless j is an object whose keys are all in `allowed`.
void expect_object(const json& j, const std::string& path,
                   std::initializer_list<const char*> allowed);
void require_key(const json& obj, const std::string& path, const char* key);

double number(const json& obj, const std::string& path, const char* key, double fallback, Range r);
double required_number(const json& obj, const std::string& path, const char* key, Range r);
int integer(const json& obj, const std::string& path, const char* key, int fallback, Range r);
bool boolean(const json& obj, const std::string& path, const char* key, bool fallback);
std::string string(const json& obj, const std::string& path, const char* key,
                   const std::string& fallback);
std::string required_string(const json& obj, const std::string& path, const char* key);
// One of the named options (an enum's spellings): `fallback` when absent, a SceneError
// listing the allowed names otherwise.
template <typename E>
E choice(const json& obj, const std::string& path, const char* key, E fallback,
         std::initializer_list<std::pair<const char*, E>> options) {
  if (!obj.contains(key)) return fallback;
  const std::string got = string(obj, path, key, "");
  std::string allowed;
  for (const auto& [name, value] : options) {
    if (got == name) return value;
    allowed += (allowed.empty() ? "\"" : ", \"") + std::string(name) + "\"";
  }
  throw SceneError(key_path(path, key), "is '" + got + "' (allowed: " + allowed + ")");
}
Vec3d vec3(const json& obj, const std::string& path, const char* key, const Vec3d& fallback);
Vec3d required_vec3(const json& obj, const std::string& path, const char* key);

}  // namespace pec::json_read
