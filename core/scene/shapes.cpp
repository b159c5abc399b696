#include "core/scene/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pec {

namespace {

// Relative tolerance (times the spacing) for every lattice comparison: lattice points often sit
// exactly on a face or at exactly `layers` spacings from it (radius = 10 spacing, say), and
// without it round-off would decide whether such a point is kept, differently on each platform.
constexpr double kRelTol = 1e-9;
constexpr double kFlushStretch = 0.05;  // sample_box_flush: most a step may differ from the spacing

// Largest lattice a sampler walks; beyond it the spacing is surely a unit mistake, and the loop
// would run for hours or exhaust memory instead of failing with a message.
constexpr double kMaxLatticeCells = 2147483647.0;

// The axis is assumed unit, but a zero or non-finite one must not poison every distance with
// NaN; such an axis is as good as invalid, so fall back to the world up axis.
Vec3d unit_or_up(const Vec3d& a) {
  const double n = norm(a);
  if (!(n > 0) || !std::isfinite(n)) return {0, 1, 0};
  return a / n;
}

struct Vec2 {
  double x, y;
};

double length2(double x, double y) { return std::sqrt(x * x + y * y); }

// Distance from q to the segment a-b in a meridian half-plane; a zero-length segment is a point.
double segment_distance(Vec2 q, Vec2 a, Vec2 b) {
  const double ex = b.x - a.x, ey = b.y - a.y;
  const double l2 = ex * ex + ey * ey;
  double t = 0;
  if (l2 > 0) t = std::clamp(((q.x - a.x) * ex + (q.y - a.y) * ey) / l2, 0.0, 1.0);
  return length2(q.x - (a.x + t * ex), q.y - (a.y + t * ey));
}

// (distance along the axis from c, distance from the axis line) of p.
Vec2 axial_radial(const Vec3d& p, const Vec3d& c, const Vec3d& axis) {
  const Vec3d d = p - c;
  const double h = dot(d, axis);
  return {h, norm(d - h * axis)};
}

Vec3d box_center(const Shape& s) { return 0.5 * (s.min + s.max); }

// A point of a turned box in the box's own (axis-aligned) frame.
Vec3d in_box_frame(const Shape& s, const Vec3d& p) {
  if (s.angle == 0) return p;
  const Vec3d c = box_center(s);
  return c + rotate(p - c, unit_or_up(s.turn_axis), -s.angle);
}

double box_sdf(const Vec3d& mn, const Vec3d& mx, const Vec3d& p) {
  double outside2 = 0, inside = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double q = std::max(mn[i] - p[i], p[i] - mx[i]);
    if (q > 0) outside2 += q * q;
    inside = std::max(inside, q);
  }
  return outside2 > 0 ? std::sqrt(outside2) : inside;
}

// Cylinder of the given radius and total height whose axis midpoint is c.
double cylinder_sdf(const Vec3d& c, const Vec3d& axis, double radius, double height,
                    const Vec3d& p) {
  const Vec2 hr = axial_radial(p, c, axis);
  const double dr = hr.y - radius, dh = std::abs(hr.x) - 0.5 * height;
  const double inside = std::min(std::max(dr, dh), 0.0);
  return inside + length2(std::max(dr, 0.0), std::max(dh, 0.0));
}

// Frustum from the bottom disc (c, rb) to the top disc (c + height axis, rt). A solid of
// revolution: the distance is the one, in the meridian half-plane (radial, axial), to its
// profile (bottom cap, slanted side, top cap); the axis itself is no surface.
double frustum_sdf(const Vec3d& c, const Vec3d& axis, double rb, double rt, double height,
                   const Vec3d& p) {
  const Vec2 hr = axial_radial(p, c, axis);
  const Vec2 q{hr.y, hr.x};
  const Vec2 b0{0, 0}, b1{rb, 0}, t1{rt, height}, t0{0, height};
  const double d = std::min(
      {segment_distance(q, b0, b1), segment_distance(q, b1, t1), segment_distance(q, t1, t0)});
  const bool inside =
      hr.x > 0 && hr.x < height && hr.y < rb + (rt - rb) * (hr.x / height);  // height > 0 here
  return inside ? -d : d;
}

// Half-extent along world axis i of a disc of radius r perpendicular to the unit axis.
double disc_extent(const Vec3d& axis, int i, double r) {
  return r * std::sqrt(std::max(0.0, 1.0 - axis[i] * axis[i]));
}

// Bounds of the convex hull of two parallel discs (cylinder, frustum).
void two_disc_bounds(const Vec3d& c0, double r0, const Vec3d& c1, double r1, const Vec3d& axis,
                     Vec3d& lo, Vec3d& hi) {
  for (int i = 0; i < 3; ++i) {
    const double e0 = disc_extent(axis, i, r0), e1 = disc_extent(axis, i, r1);
    lo[i] = std::min(c0[i] - e0, c1[i] - e1);
    hi[i] = std::max(c0[i] + e0, c1[i] + e1);
  }
}

void solid_bounds(const Shape& s, Vec3d& lo, Vec3d& hi) {
  const Vec3d axis = unit_or_up(s.axis);
  switch (s.type) {
    case ShapeType::Box:
    case ShapeType::BoxContainer:
      lo = s.min;
      hi = s.max;
      if (s.angle != 0) {  // the turned corners' bounds
        const Vec3d c = box_center(s), a = unit_or_up(s.turn_axis);
        lo = hi = c;
        for (int k = 0; k < 8; ++k) {
          const Vec3d corner{k & 1 ? s.max.x : s.min.x, k & 2 ? s.max.y : s.min.y,
                             k & 4 ? s.max.z : s.min.z};
          const Vec3d q = c + rotate(corner - c, a, s.angle);
          for (int i = 0; i < 3; ++i) {
            lo[i] = std::min(lo[i], q[i]);
            hi[i] = std::max(hi[i], q[i]);
          }
        }
      }
      return;
    case ShapeType::Sphere:
    case ShapeType::Bowl: {
      const Vec3d r{s.radius, s.radius, s.radius};
      lo = s.center - r;
      hi = s.center + r;
      return;
    }
    case ShapeType::Cylinder: {
      const Vec3d half = (0.5 * s.height) * axis;
      two_disc_bounds(s.center - half, s.radius, s.center + half, s.radius, axis, lo, hi);
      return;
    }
    case ShapeType::CylinderTank:
      two_disc_bounds(s.center, s.radius, s.center + s.height * axis, s.radius, axis, lo, hi);
      return;
    case ShapeType::Funnel:
      two_disc_bounds(s.center, s.radius_bottom, s.center + s.height * axis, s.radius_top, axis, lo,
                      hi);
      return;
    case ShapeType::Torus:
      // The tube centre line is a circle of major_radius; the tube adds a ball of minor_radius.
      for (int i = 0; i < 3; ++i) {
        const double e = disc_extent(axis, i, s.major_radius) + s.minor_radius;
        lo[i] = s.center[i] - e;
        hi[i] = s.center[i] + e;
      }
      return;
    case ShapeType::Capsule:
      for (int i = 0; i < 3; ++i) {
        lo[i] = std::min(s.p0[i], s.p1[i]) - s.radius;
        hi[i] = std::max(s.p0[i], s.p1[i]) + s.radius;
      }
      return;
    case ShapeType::Ellipsoid:
      lo = s.center - s.radii;
      hi = s.center + s.radii;
      return;
    case ShapeType::Mesh:
      lo = s.mesh ? s.mesh->lo() : Vec3d();
      hi = s.mesh ? s.mesh->hi() : Vec3d();
      return;
    case ShapeType::Union: {
      lo = Vec3d(INFINITY, INFINITY, INFINITY);
      hi = Vec3d(-INFINITY, -INFINITY, -INFINITY);
      for (const Shape& part : s.parts) {
        Vec3d a, b;
        solid_bounds(part, a, b);
        for (int i = 0; i < 3; ++i) {
          lo[i] = std::min(lo[i], a[i]);
          hi[i] = std::max(hi[i], b[i]);
        }
      }
      if (s.parts.empty()) lo = hi = Vec3d{};
      return;
    }
  }
  lo = hi = Vec3d{};
}

// Ellipsoid with semi-axes r about c: the distance estimate k0 (k0 - 1) / k1 with k0 =
// |q / r|, k1 = |q / r^2| (q = p - c). It is exact on the surface and on the axes, has the
// right sign everywhere, and is within the ratio of the largest to the smallest semi-axis
// of the true distance elsewhere: enough to fill the interior and to pick a boundary shell.
double ellipsoid_sdf(const Vec3d& c, const Vec3d& r, const Vec3d& p) {
  const Vec3d q = p - c;
  const Vec3d a{q.x / r.x, q.y / r.y, q.z / r.z}, b{a.x / r.x, a.y / r.y, a.z / r.z};
  const double k0 = norm(a), k1 = norm(b);
  if (!(k1 > 0)) return -std::min({r.x, r.y, r.z});  // the centre
  return k0 * (k0 - 1.0) / k1;
}

void check_spacing(double spacing) {
  if (!(spacing > 0) || !std::isfinite(spacing))
    throw std::invalid_argument("shape sampling: spacing must be positive and finite, got " +
                                std::to_string(spacing));
}

// Visits the lattice points origin + i spacing (i integer per axis) inside [lo, hi] and keeps
// those `keep` accepts. Each point is computed from its index, not accumulated, so a long row
// does not drift off the lattice.
template <typename Keep>
std::vector<Vec3d> sample_lattice(const Vec3d& origin, double spacing, const Vec3d& lo,
                                  const Vec3d& hi, Keep keep) {
  long long first[3], count[3];
  double cells = 1;
  for (int i = 0; i < 3; ++i) {
    const double a = std::ceil((lo[i] - origin[i]) / spacing - kRelTol);
    const double b = std::floor((hi[i] - origin[i]) / spacing + kRelTol);
    if (!std::isfinite(a) || !std::isfinite(b))
      throw std::invalid_argument("shape sampling: the shape has non-finite coordinates");
    const double n = std::max(0.0, b - a + 1);
    cells *= n;
    if (cells > kMaxLatticeCells)
      throw std::invalid_argument("shape sampling: spacing " + std::to_string(spacing) +
                                  " is too small for the shape (more than 2^31 lattice cells)");
    first[i] = static_cast<long long>(a);
    count[i] = static_cast<long long>(n);
  }
  std::vector<Vec3d> out;
  for (long long k = 0; k < count[2]; ++k) {
    const double z = origin.z + static_cast<double>(first[2] + k) * spacing;
    for (long long j = 0; j < count[1]; ++j) {
      const double y = origin.y + static_cast<double>(first[1] + j) * spacing;
      for (long long i = 0; i < count[0]; ++i) {
        const Vec3d p{origin.x + static_cast<double>(first[0] + i) * spacing, y, z};
        if (keep(p)) out.push_back(p);
      }
    }
  }
  return out;
}

// Solid shapes: the box lattice starts half a spacing in from min, the others are centred.
Vec3d solid_lattice_origin(const Shape& s, double spacing) {
  switch (s.type) {
    case ShapeType::Box:
      return s.min + Vec3d{0.5 * spacing, 0.5 * spacing, 0.5 * spacing};
    case ShapeType::Capsule:
      return 0.5 * (s.p0 + s.p1);
    case ShapeType::Union: {
      // The first part's lattice: a union of pieces that start on one lattice stays on it.
      return s.parts.empty() ? Vec3d{} : solid_lattice_origin(s.parts.front(), spacing);
    }
    default:
      return s.center;
  }
}

// Fills whole lattice cells only, so each particle's spacing^3 cell lies inside the box and a
// box n spacings wide gets exactly n particles per axis (the tolerance keeps n when the width is
// n spacings up to round-off).
std::vector<Vec3d> sample_box_volume(const Shape& s, double spacing) {
  const Vec3d origin = solid_lattice_origin(s, spacing);
  Vec3d hi = origin;
  for (int i = 0; i < 3; ++i) {
    const double n = std::floor((s.max[i] - s.min[i]) / spacing + kRelTol);
    if (!std::isfinite(n))
      throw std::invalid_argument("shape sampling: the box has non-finite coordinates");
    if (n < 1) return {};
    hi[i] = origin[i] + (n - 1) * spacing;
  }
  std::vector<Vec3d> pts =
      sample_lattice(origin, spacing, origin, hi, [](const Vec3d&) { return true; });
  // A turned box keeps its own lattice, turned with it: its faces stay flat planes of
  // particles, n per axis, instead of the stairs a world lattice would cut.
  if (s.angle != 0) {
    const Vec3d c = box_center(s), a = unit_or_up(s.turn_axis);
    for (Vec3d& p : pts) p = c + rotate(p - c, a, s.angle);
  }
  return pts;
}

// A fluid box's step along one axis: W / round(W / spacing) where that is within
// kFlushStretch of the spacing, the spacing itself on a whole number of spacings (so such a
// box keeps the lattice it always had, bit for bit) or where the box is too thin to stretch.
double flush_step(double width, double spacing) {
  const double cells = width / spacing, whole = std::round(cells);
  if (!std::isfinite(cells))
    throw std::invalid_argument("shape sampling: the box has non-finite coordinates");
  if (whole < 1 || std::abs(cells - whole) < kRelTol) return spacing;
  const double step = width / whole;
  return std::abs(step / spacing - 1.0) <= kFlushStretch ? step : spacing;
}

// A fluid box's rows along one axis (sample_box_flush): on the lattice min + (i + 1/2)
// spacing where the step is the spacing, as sample_box_volume places them, else n rows
// min + (i + 1/2) W / n. A box container's cavity rows are these where they stretch.
std::vector<double> box_fill_rows(double mn, double mx, double spacing) {
  const double step = flush_step(mx - mn, spacing);
  std::vector<double> r;
  if (step == spacing) {
    const double origin = mn + 0.5 * spacing, n = std::floor((mx - mn) / spacing + kRelTol);
    for (long long i = 0; i < static_cast<long long>(n); ++i)
      r.push_back(origin + static_cast<double>(i) * spacing);
  } else {
    const double n = std::round((mx - mn) / spacing);
    for (long long i = 0; i < static_cast<long long>(n); ++i)
      r.push_back(mn + (static_cast<double>(i) + 0.5) * step);
  }
  return r;
}

// One axis of a box container's wall lattice: `layers` planes at (k + 1/2) spacing outside
// each face and, between them, the rows of a fluid box filling the cavity (sample_box_flush:
// W / n apart, n = round(W / spacing)), so that water filling the container is one spacing
// from its first wall layer on every side and the walls across this axis (the floor, for x)
// run under the water's own columns. A cavity too narrow to stretch (under 10 spacings)
// keeps the spacing and its seam (below).
struct WallCoordinate {
  double x;
  bool outside;      // a wall plane, not the cavity's lattice
  double width = 0;  // the row's share of the axis (the step; 0: the spacing)
};

// Rows of a box container along one axis (cavity lattice plus planes), an upper bound, from
// the arithmetic alone so that a hopeless spacing is refused before anything is allocated.
double box_wall_axis_rows(double mn, double mx, double spacing, int layers) {
  const double cells = (mx - mn) / spacing;
  if (!std::isfinite(cells))
    throw std::invalid_argument("shape sampling: the container has non-finite coordinates");
  return std::ceil(cells) + 2.0 * layers + 1.0;
}

std::vector<WallCoordinate> box_wall_axis(double mn, double mx, double spacing, int layers) {
  const double tol = kRelTol * spacing;
  // Each coordinate is origin + i spacing, as sample_lattice computes it, so that a cavity a
  // whole number of spacings wide gets the very lattice it always had.
  const double origin = mn + 0.5 * spacing;
  const double cells = (mx - mn) / spacing, whole = std::round(cells);
  std::vector<WallCoordinate> c;
  for (int k = layers; k >= 1; --k) c.push_back({origin - k * spacing, true});
  if (const double step = flush_step(mx - mn, spacing); step != spacing) {
    for (double x : box_fill_rows(mn, mx, spacing)) c.push_back({x, false, step});
    for (int k = 0; k < layers; ++k) c.push_back({mx + (k + 0.5) * spacing, true});
    return c;
  }
  for (long long i = 0;; ++i) {
    const double x = origin + static_cast<double>(i) * spacing;
    if (!(x < mx - tol)) break;
    c.push_back({x, false});
  }
  const bool on_lattice = std::abs(cells - whole) < kRelTol;
  const auto plane = [&](int k) {
    return on_lattice ? origin + (whole + k) * spacing : mx + (k + 0.5) * spacing;
  };
  // On the unstretched lattice the last cavity row is 1 + f spacings from the max face's first
  // plane (f < 1/2) or f (f > 1/2). The planes across this axis leak fluid through a seam wider
  // than the lattice (1.5 spacings let water through the duck's floor, 1.25 still did: its
  // step fell from 1.2 to 0.34 ms), so one row is added halfway wherever the seam is wider than
  // a spacing: a wall denser there (gaps of 0.5-0.75 spacings), never sparser.
  if (plane(0) - c.back().x > spacing * (1 + 1e-6))
    c.push_back({0.5 * (c.back().x + plane(0)), false});
  for (int k = 0; k < layers; ++k) c.push_back({plane(k), true});
  return c;
}

// The points of sample_box_container and, when `cells` is given, each one's lattice cell.
std::vector<Vec3d> box_container_points(const Shape& s, double spacing, int layers,
                                        std::vector<double>* cells) {
  double rows = 1;
  for (int i = 0; i < 3; ++i) rows *= box_wall_axis_rows(s.min[i], s.max[i], spacing, layers);
  if (rows > kMaxLatticeCells)
    throw std::invalid_argument("shape sampling: spacing " + std::to_string(spacing) +
                                " is too small for the shape (more than 2^31 lattice cells)");
  const std::vector<WallCoordinate> ax = box_wall_axis(s.min.x, s.max.x, spacing, layers),
                                    ay = box_wall_axis(s.min.y, s.max.y, spacing, layers),
                                    az = box_wall_axis(s.min.z, s.max.z, spacing, layers);
  std::vector<Vec3d> out;
  for (const WallCoordinate& z : az)
    for (const WallCoordinate& y : ay) {
      if (s.open_top && y.outside && y.x > s.max.y) continue;
      for (const WallCoordinate& x : ax)
        if (x.outside || y.outside || z.outside) {
          out.push_back({x.x, y.x, z.x});
          const auto w = [&](const WallCoordinate& c) { return c.width > 0 ? c.width : spacing; };
          if (cells) cells->push_back(w(x) * w(y) * w(z));
        }
    }
  return out;
}

std::vector<Vec3d> sample_box_container(const Shape& s, double spacing, int layers) {
  return box_container_points(s, spacing, layers, nullptr);
}

// Curved containers centre their lattice on `center` offset by half a spacing on every world
// axis: with an upright axis the bottom of a tank or funnel is then at (k + 1/2) spacing below
// the cavity, like the box_container walls (sample_box_container), so a fluid box resting on the
// bottom (particles at min + (i + 1/2) spacing) is one spacing from the first wall layer and
// `layers` planes of wall lie under it. A lattice through `center` itself would put a plane on the
// cavity surface (not a wall particle) and keep only layers - 1 planes below it.
Vec3d container_lattice_origin(const Shape& s, double spacing) {
  const Vec3d half{0.5 * spacing, 0.5 * spacing, 0.5 * spacing};
  return s.center + half;
}

}  // namespace

const char* shape_type_name(ShapeType t) {
  switch (t) {
    case ShapeType::Box:
      return "box";
    case ShapeType::Sphere:
      return "sphere";
    case ShapeType::Cylinder:
      return "cylinder";
    case ShapeType::Torus:
      return "torus";
    case ShapeType::Capsule:
      return "capsule";
    case ShapeType::Ellipsoid:
      return "ellipsoid";
    case ShapeType::Mesh:
      return "mesh";
    case ShapeType::Union:
      return "union";
    case ShapeType::BoxContainer:
      return "box_container";
    case ShapeType::CylinderTank:
      return "cylinder_tank";
    case ShapeType::Funnel:
      return "funnel";
    case ShapeType::Bowl:
      return "bowl";
  }
  return "unknown";
}

bool is_container(ShapeType t) {
  return t == ShapeType::BoxContainer || t == ShapeType::CylinderTank || t == ShapeType::Funnel ||
         t == ShapeType::Bowl;
}

double signed_distance(const Shape& s, const Vec3d& p) {
  const Vec3d axis = unit_or_up(s.axis);
  switch (s.type) {
    case ShapeType::Box:
    case ShapeType::BoxContainer:
      return box_sdf(s.min, s.max, in_box_frame(s, p));
    case ShapeType::Sphere:
    case ShapeType::Bowl:
      return norm(p - s.center) - s.radius;
    case ShapeType::Cylinder:
      return cylinder_sdf(s.center, axis, s.radius, s.height, p);
    case ShapeType::CylinderTank:
      return cylinder_sdf(s.center + (0.5 * s.height) * axis, axis, s.radius, s.height, p);
    case ShapeType::Torus: {
      const Vec2 hr = axial_radial(p, s.center, axis);
      return length2(hr.y - s.major_radius, hr.x) - s.minor_radius;
    }
    case ShapeType::Capsule: {
      const Vec3d e = s.p1 - s.p0;
      const double l2 = dot(e, e);
      const double t = l2 > 0 ? std::clamp(dot(p - s.p0, e) / l2, 0.0, 1.0) : 0.0;
      return norm(p - (s.p0 + t * e)) - s.radius;
    }
    case ShapeType::Funnel:
      return frustum_sdf(s.center, axis, s.radius_bottom, s.radius_top, s.height, p);
    case ShapeType::Ellipsoid:
      return ellipsoid_sdf(s.center, s.radii, p);
    case ShapeType::Mesh:
      return s.mesh ? s.mesh->signed_distance(p) : std::numeric_limits<double>::infinity();
    case ShapeType::Union: {
      double d = std::numeric_limits<double>::infinity();
      for (const Shape& part : s.parts) d = std::min(d, signed_distance(part, p));
      return d;
    }
  }
  return std::numeric_limits<double>::infinity();
}

void shape_bounds(const Shape& s, double spacing, int layers, Vec3d& lo, Vec3d& hi) {
  solid_bounds(s, lo, hi);
  if (!is_container(s.type)) return;
  // One spacing more than the wall thickness, so the outermost wall layer is inside the bounds
  // whatever the lattice offset.
  const double m = (std::max(layers, 0) + 1) * spacing;
  const Vec3d margin{m, m, m};
  lo -= margin;
  hi += margin;
}

namespace {
// A box wall's rows along one axis: n = ceil(W / spacing) rows W / n apart, the first and
// last half a row inside the faces. A box on the spacing's lattice leaves up to a spacing of
// slack at its max faces; where such a face abuts another wall (the cookie's divider against
// its dish's back wall, 0.08 m at 1.47 mm: 1.4 spacings between the two) water seeps into the
// seam and is shot out of it (179 m/s within 0.06 s). Never sparser than the spacing.
std::vector<double> box_wall_rows(double mn, double mx, double spacing) {
  const double n = std::ceil((mx - mn) / spacing - kRelTol);  // >= 1: box_wall_off_lattice
  std::vector<double> r;
  for (long long i = 0; i < static_cast<long long>(n); ++i)
    r.push_back(mn + (static_cast<double>(i) + 0.5) * (mx - mn) / n);
  return r;
}

// A box that is no whole number of spacings wide along some axis: its wall takes the rows of
// box_wall_rows (the spacing's lattice leaves a seam at its max faces). False for a box too thin
// to sample (under a spacing), which sample_box_volume refuses as it always did.
bool box_wall_off_lattice(const Shape& s, double spacing) {
  bool off = false;
  for (int i = 0; i < 3; ++i) {
    const double w = (s.max[i] - s.min[i]) / spacing;
    if (!(w >= 1 - kRelTol)) return false;  // too thin, or not finite: the plain path says so
    off = off || std::abs(w - std::round(w)) >= kRelTol;
  }
  return off;
}

// The wall particles of a box off the lattice (box_wall_off_lattice): the rows of box_wall_rows
// within `layers` rows of a face and, when `cells` is given, each one's cell (the product of
// its three steps).
std::vector<Vec3d> box_wall_points(const Shape& s, double spacing, int layers,
                                   std::vector<double>* cells) {
  double lattice = 1;
  for (int i = 0; i < 3; ++i) lattice *= std::ceil((s.max[i] - s.min[i]) / spacing) + 1;
  if (lattice > kMaxLatticeCells)
    throw std::invalid_argument("shape sampling: spacing " + std::to_string(spacing) +
                                " is too small for the shape (more than 2^31 lattice cells)");
  const std::vector<double> rx = box_wall_rows(s.min.x, s.max.x, spacing),
                            ry = box_wall_rows(s.min.y, s.max.y, spacing),
                            rz = box_wall_rows(s.min.z, s.max.z, spacing);
  const auto near_face = [&](std::size_t i, std::size_t n) {
    return i < static_cast<std::size_t>(layers) || i + static_cast<std::size_t>(layers) >= n;
  };
  const auto step = [](const std::vector<double>& r, double mn, double mx) {
    return (mx - mn) / static_cast<double>(r.size());
  };
  const double cell =
      step(rx, s.min.x, s.max.x) * step(ry, s.min.y, s.max.y) * step(rz, s.min.z, s.max.z);
  const Vec3d c = box_center(s), a = unit_or_up(s.turn_axis);
  std::vector<Vec3d> pts;
  for (std::size_t k = 0; k < rz.size(); ++k)
    for (std::size_t j = 0; j < ry.size(); ++j)
      for (std::size_t i = 0; i < rx.size(); ++i) {
        if (!(near_face(i, rx.size()) || near_face(j, ry.size()) || near_face(k, rz.size())))
          continue;
        const Vec3d p{rx[i], ry[j], rz[k]};
        pts.push_back(s.angle != 0 ? c + rotate(p - c, a, s.angle) : p);
        if (cells) cells->push_back(cell);
      }
  return pts;
}
}  // namespace

BoundaryFill sample_boundary_cells(const Shape& s, double spacing, int layers) {
  BoundaryFill fill;
  if (s.type == ShapeType::BoxContainer && layers > 0) {
    check_spacing(spacing);
    fill.points = box_container_points(s, spacing, layers, &fill.cells);
  } else if (s.type == ShapeType::Box && layers > 0 && box_wall_off_lattice(s, spacing)) {
    check_spacing(spacing);
    fill.points = box_wall_points(s, spacing, layers, &fill.cells);
  } else {
    fill.points = sample_boundary(s, spacing, layers);
    fill.cells.assign(fill.points.size(), spacing * spacing * spacing);
  }
  return fill;
}

BoxFill sample_box_flush(const Shape& s, double spacing) {
  if (s.type != ShapeType::Box)
    throw std::invalid_argument(std::string("sample_box_flush: ") + shape_type_name(s.type) +
                                " is not a box");
  check_spacing(spacing);
  BoxFill fill;
  fill.cell = 1;
  bool kept = true;
  for (int i = 0; i < 3; ++i) {
    const double step = flush_step(s.max[i] - s.min[i], spacing);
    fill.cell *= step;
    kept = kept && step == spacing;
  }
  if (kept) {
    fill.points = sample_box_volume(s, spacing);
    return fill;
  }
  const std::vector<double> rx = box_fill_rows(s.min.x, s.max.x, spacing),
                            ry = box_fill_rows(s.min.y, s.max.y, spacing),
                            rz = box_fill_rows(s.min.z, s.max.z, spacing);
  if (static_cast<double>(rx.size()) * static_cast<double>(ry.size()) *
          static_cast<double>(rz.size()) >
      kMaxLatticeCells)
    throw std::invalid_argument("shape sampling: spacing " + std::to_string(spacing) +
                                " is too small for the shape (more than 2^31 lattice cells)");
  fill.points.reserve(rx.size() * ry.size() * rz.size());
  const Vec3d c = box_center(s), a = unit_or_up(s.turn_axis);
  for (double z : rz)
    for (double y : ry)
      for (double x : rx) {
        const Vec3d p{x, y, z};
        fill.points.push_back(s.angle != 0 ? c + rotate(p - c, a, s.angle) : p);
      }
  return fill;
}

std::vector<Vec3d> sample_volume(const Shape& s, double spacing) {
  if (is_container(s.type))
    throw std::invalid_argument(std::string("sample_volume: ") + shape_type_name(s.type) +
                                " is a container; it has walls (sample_boundary), no volume");
  check_spacing(spacing);
  if (s.type == ShapeType::Box) return sample_box_volume(s, spacing);
  Vec3d lo, hi;
  solid_bounds(s, lo, hi);
  const double tol = kRelTol * spacing;
  return sample_lattice(solid_lattice_origin(s, spacing), spacing, lo, hi,
                        [&](const Vec3d& p) { return signed_distance(s, p) < -tol; });
}

std::vector<Vec3d> sample_boundary(const Shape& s, double spacing, int layers) {
  check_spacing(spacing);
  if (layers <= 0) return {};
  const double tol = kRelTol * spacing;
  const double thickness = layers * spacing;

  if (s.type == ShapeType::Box && box_wall_off_lattice(s, spacing))
    return box_wall_points(s, spacing, layers, nullptr);
  if (!is_container(s.type)) {
    std::vector<Vec3d> pts = sample_volume(s, spacing);
    pts.erase(
        std::remove_if(pts.begin(), pts.end(),
                       [&](const Vec3d& p) { return !(signed_distance(s, p) > -thickness + tol); }),
        pts.end());
    return pts;
  }
  // A box takes its planes from each face; the curved containers below share one lattice.
  if (s.type == ShapeType::BoxContainer) return sample_box_container(s, spacing, layers);

  Vec3d lo, hi;
  shape_bounds(s, spacing, layers, lo, hi);
  const Vec3d origin = container_lattice_origin(s, spacing);
  const auto in_wall = [&](double d) { return d > tol && d < thickness - tol; };
  const Vec3d axis = unit_or_up(s.axis);

  switch (s.type) {
    case ShapeType::CylinderTank:
      return sample_lattice(origin, spacing, lo, hi, [&](const Vec3d& p) {
        if (s.open_top && dot(p - s.center, axis) > s.height - tol) return false;
        return in_wall(signed_distance(s, p));
      });
    case ShapeType::Funnel:
      return sample_lattice(origin, spacing, lo, hi, [&](const Vec3d& p) {
        const double h = dot(p - s.center, axis);
        if (!(h > tol && h < s.height - tol)) return false;
        return in_wall(signed_distance(s, p));
      });
    case ShapeType::Bowl:
      return sample_lattice(origin, spacing, lo, hi, [&](const Vec3d& p) {
        if (p.y - s.center.y > tol) return false;
        return in_wall(signed_distance(s, p));
      });
    default:
      return {};
  }
}

}  // namespace pec
