#pragma once
// What got out: the scenes poured into a box container count the fluid that passed its
// walls, the breaking scenes the solid that did.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/state.hpp"

namespace pec::validation {

// Fluid particles more than a spacing past a box container's cavity (`box`: its shape's
// JSON), and those removed for leaving the domain.
inline double escaped_from(const nlohmann::json& box, const ParticleState& s, double dx) {
  double n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.kind[i] == static_cast<std::uint8_t>(Kind::Removed)) {
      ++n;
      continue;
    }
    if (s.kind[i] != static_cast<std::uint8_t>(Kind::Fluid)) continue;
    for (int a = 0; a < 3; ++a)
      if (s.x[i][a] < box["min"][a].get<double>() - dx ||
          s.x[i][a] > box["max"][a].get<double>() + dx) {
        ++n;
        break;
      }
  }
  return n;
}

// Solid particles that got through a box container's walls, over the whole run: more than a
// spacing under its floor, or past a side wall at a height below the rim (debris thrown over
// the rim is counted apart, in over_rim). A particle first seen past a side wall went over
// when it was above the rim in the frame before, inside, or where either flight crosses the
// wall's plane above the rim (ballistic, gravity g down y): forward from that frame, or back
// from this one (outside the walls nothing but gravity acts on it). The second catches a
// crumb thrown between two frames: the cookie's, lying near the divider, was at 12-23 m/s
// one frame later, and the forward flight from rest said "through".
struct SolidEscapes {
  std::set<std::int64_t> over_rim, through;        // ids
  nlohmann::json where = nlohmann::json::array();  // the first 20 through: id, x, v

  void update(const nlohmann::json& box, const ParticleState& s, double dx, double g = 9.81) {
    const double floor = box["min"][1].get<double>(), rim = box["max"][1].get<double>();
    std::map<std::int64_t, std::pair<Vec3d, Vec3d>> now;  // id -> (x, v) inside the walls
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (s.kind[i] != static_cast<std::uint8_t>(Kind::Solid)) continue;
      const std::int64_t id = s.id[i];
      if (over_rim.count(id) || through.count(id)) continue;
      int side = -1;  // the axis (0 or 2) of the side wall it is past
      double plane = 0;
      for (int a = 0; a < 3; a += 2) {
        const double lo = box["min"][a].get<double>(), hi = box["max"][a].get<double>();
        if (!(s.x[i][a] >= lo - dx)) side = a, plane = lo;
        if (!(s.x[i][a] <= hi + dx)) side = a, plane = hi;
      }
      bool out = false;
      if (side >= 0) {
        const auto last = inside_.find(id);
        bool over = last == inside_.end() ? s.x[i].y >= rim : last->second.first.y >= rim;
        // The height where a flight from (x0, v0) crosses the wall's plane, dir = +1 forward
        // in time, -1 back; below the rim where it does not cross.
        const auto crossing = [&](const Vec3d& x0, const Vec3d& v0, double dir) {
          const double vn = dir * v0[side];
          const double t = std::abs(vn) > 0 ? (plane - x0[side]) / vn : -1;
          return t >= 0 ? x0.y + dir * v0.y * t - 0.5 * g * t * t : rim - 1;
        };
        if (!over && last != inside_.end())
          over = crossing(last->second.first, last->second.second, 1) >= rim;
        over = over || crossing(s.x[i], s.v[i], -1) >= rim;
        (over ? over_rim : through).insert(id);
        out = !over;
      } else if (!(s.x[i].y >= floor - dx)) {
        through.insert(id);
        out = true;
      } else {
        now[id] = {s.x[i], s.v[i]};
      }
      if (out && where.size() < 20)
        where.push_back({{"id", id},
                         {"x", {s.x[i].x, s.x[i].y, s.x[i].z}},
                         {"v", {s.v[i].x, s.v[i].y, s.v[i].z}}});
    }
    inside_ = std::move(now);
  }

 private:
  std::map<std::int64_t, std::pair<Vec3d, Vec3d>> inside_;  // the last frame's, by id
};

}  // namespace pec::validation
