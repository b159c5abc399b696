#include "core/scene/json_reader.hpp"

#include <cmath>
#include <sstream>

namespace pec::json_read {

std::string number_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s << v;
  return s.str();
}

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Range::text() const {
  return std::string(lo_open ? "(" : "[") + number_text(lo) + ", " + number_text(hi) +
         (hi_open ? ")" : "]");
}

Range any() { return Range{}; }
Range positive() { return Range{0.0, std::numeric_limits<double>::infinity(), true, true}; }
Range non_negative() { return Range{0.0, std::numeric_limits<double>::infinity(), false, true}; }
Range closed(double lo, double hi) { return Range{lo, hi, false, false}; }
Range open(double lo, double hi) { return Range{lo, hi, true, true}; }
Range open_closed(double lo, double hi) { return Range{lo, hi, true, false}; }
Range closed_open(double lo, double hi) { return Range{lo, hi, false, true}; }

std::string key_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}
std::string index_path(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

std::string type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::object:
      return "an object";
    case json::value_t::array:
      return "an array";
    case json::value_t::string:
      return "a string";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "a number";
    default:
      return "an unsupported value";
  }
}

void expect_object(const json& j, const std::string& path,
                   std::initializer_list<const char*> allowed) {
  if (!j.is_object())
    throw SceneError(path.empty() ? "(top level)" : path,
                     "expected an object, got " + type_name(j));
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const char* a : allowed) known = known || it.key() == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      throw SceneError(key_path(path, it.key()), "unknown key (allowed here: " + list + ")");
    }
  }
}

void require_key(const json& obj, const std::string& path, const char* key) {
  if (!obj.contains(key)) throw SceneError(key_path(path, key), "required key is missing");
}

namespace {
double to_number(const json& v, const std::string& p, Range r) {
  if (!v.is_number())
    throw SceneError(p, "expected a number in " + r.text() + ", got " + type_name(v));
  const double d = v.get<double>();
  if (!r.contains(d)) throw SceneError(p, "must be in " + r.text() + ", got " + number_text(d));
  return d;
}
Vec3d to_vec3(const json& v, const std::string& p) {
  if (!v.is_array() || v.size() != 3)
    throw SceneError(p, "expected an array of 3 numbers, got " + type_name(v) +
                            (v.is_array() ? " of " + std::to_string(v.size()) : ""));
  Vec3d out;
  for (int k = 0; k < 3; ++k) out[k] = to_number(v[k], index_path(p, k), any());
  return out;
}
}  // namespace

double number(const json& obj, const std::string& path, const char* key, double fallback, Range r) {
  if (!obj.contains(key)) return fallback;
  return to_number(obj.at(key), key_path(path, key), r);
}

double required_number(const json& obj, const std::string& path, const char* key, Range r) {
  require_key(obj, path, key);
  return to_number(obj.at(key), key_path(path, key), r);
}

int integer(const json& obj, const std::string& path, const char* key, int fallback, Range r) {
  if (!obj.contains(key)) return fallback;
  const json& v = obj.at(key);
  const std::string p = key_path(path, key);
  if (!v.is_number_integer())
    throw SceneError(p, "expected an integer in " + r.text() + ", got " + type_name(v));
  const double d = static_cast<double>(v.get<long long>());
  if (!r.contains(d)) throw SceneError(p, "must be in " + r.text() + ", got " + number_text(d));
  return static_cast<int>(d);
}

bool boolean(const json& obj, const std::string& path, const char* key, bool fallback) {
  if (!obj.contains(key)) return fallback;
  const json& v = obj.at(key);
  if (!v.is_boolean())
    throw SceneError(key_path(path, key), "expected true or false, got " + type_name(v));
  return v.get<bool>();
}

std::string string(const json& obj, const std::string& path, const char* key,
                   const std::string& fallback) {
  if (!obj.contains(key)) return fallback;
  const json& v = obj.at(key);
  if (!v.is_string())
    throw SceneError(key_path(path, key), "expected a string, got " + type_name(v));
  return v.get<std::string>();
}

std::string required_string(const json& obj, const std::string& path, const char* key) {
  require_key(obj, path, key);
  return string(obj, path, key, "");
}

Vec3d vec3(const json& obj, const std::string& path, const char* key, const Vec3d& fallback) {
  if (!obj.contains(key)) return fallback;
  return to_vec3(obj.at(key), key_path(path, key));
}

Vec3d required_vec3(const json& obj, const std::string& path, const char* key) {
  require_key(obj, path, key);
  return to_vec3(obj.at(key), key_path(path, key));
}

}  // namespace pec::json_read
