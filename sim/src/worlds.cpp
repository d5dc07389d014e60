#include "sightline/sim/worlds.h"
#include "generator_common.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>

#include "sightline/sim/random.h"

namespace sightline::sim {

using detail::bad_option;
using detail::in_closed;
using detail::sample_room_widths;

namespace {

constexpr double kDoorMarginM = 0.3;     // door edge to the room's side wall, at least
constexpr double kDoorClearanceM = 1.2;  // kept free of clutter in front of a door
constexpr double kMinRoomDepthM = 2.0;

// Appends triangles to a mesh, sharing vertices with identical coordinates
// among those this builder created, so every solid comes out as a closed,
// connected surface.
class MeshBuilder {
 public:
  explicit MeshBuilder(core::TriangleMesh& mesh) : mesh_(mesh) {}

  std::int32_t vertex(const core::Vec3& p) {
    const std::array<double, 3> key{p.x(), p.y(), p.z()};
    const auto it = index_.find(key);
    if (it != index_.end()) return it->second;
    if (mesh_.vertices.size() >=
        static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
      throw std::length_error("mesh exceeds 2^31 vertices");
    }
    const auto i = static_cast<std::int32_t>(mesh_.vertices.size());
    mesh_.vertices.push_back(p);
    index_.emplace(key, i);
    return i;
  }

  // Planar convex quad a-b-c-d (corners in order around it), wound so that its
  // normal points to the side of `facing`.
  void quad(const core::Vec3& a, const core::Vec3& b, const core::Vec3& c, const core::Vec3& d,
            const core::Vec3& facing) {
    const std::int32_t ia = vertex(a);
    const std::int32_t ib = vertex(b);
    const std::int32_t ic = vertex(c);
    const std::int32_t id = vertex(d);
    if ((b - a).cross(c - a).dot(facing) >= 0.0) {
      mesh_.triangles.push_back({ia, ib, ic});
      mesh_.triangles.push_back({ia, ic, id});
    } else {
      mesh_.triangles.push_back({ia, ic, ib});
      mesh_.triangles.push_back({ia, id, ic});
    }
  }

  // Triangle a-b-c wound so that its normal points to the side of `facing`.
  void triangle(const core::Vec3& a, const core::Vec3& b, const core::Vec3& c,
                const core::Vec3& facing) {
    const std::int32_t ia = vertex(a);
    const std::int32_t ib = vertex(b);
    const std::int32_t ic = vertex(c);
    if ((b - a).cross(c - a).dot(facing) >= 0.0) {
      mesh_.triangles.push_back({ia, ib, ic});
    } else {
      mesh_.triangles.push_back({ia, ic, ib});
    }
  }

 private:
  core::TriangleMesh& mesh_;
  std::map<std::array<double, 3>, std::int32_t> index_;
};

// A wall rectangle cut into cells by every opening edge; a cell is solid when
// its centre lies in no opening. Triangulating on this grid leaves no
// T-junctions, so neighbouring faces share their edges exactly.
struct WallGrid {
  std::vector<double> u;
  std::vector<double> z;
  std::vector<char> solid;  // (u.size() - 1) x (z.size() - 1), u fastest

  std::size_t cells_u() const { return u.size() - 1; }
  std::size_t cells_z() const { return z.size() - 1; }
  // Cells outside the grid count as empty, which closes the slab at its border.
  bool at(std::ptrdiff_t i, std::ptrdiff_t j) const {
    if (i < 0 || j < 0 || i >= static_cast<std::ptrdiff_t>(cells_u()) ||
        j >= static_cast<std::ptrdiff_t>(cells_z())) {
      return false;
    }
    return solid[static_cast<std::size_t>(j) * cells_u() + static_cast<std::size_t>(i)] != 0;
  }
};

void require(bool condition, const std::string& message) {
  if (!condition) throw std::invalid_argument(message);
}

void check_wall(const WallSpec& w) {
  require(std::isfinite(w.offset_m), "wall offset_m must be finite");
  require(std::isfinite(w.u_min_m) && std::isfinite(w.u_max_m) && w.u_min_m < w.u_max_m,
          "wall needs finite u_min_m < u_max_m");
  require(std::isfinite(w.z_min_m) && std::isfinite(w.z_max_m) && w.z_min_m < w.z_max_m,
          "wall needs finite z_min_m < z_max_m");
  for (std::size_t k = 0; k < w.openings.size(); ++k) {
    const WallOpening& o = w.openings[k];
    require(o.u_min_m < o.u_max_m && o.z_min_m < o.z_max_m && o.u_min_m >= w.u_min_m &&
                o.u_max_m <= w.u_max_m && o.z_min_m >= w.z_min_m && o.z_max_m <= w.z_max_m,
            "wall opening " + std::to_string(k) +
                " must be a non-empty rectangle inside the wall");  // NaN fails too
  }
}

WallGrid make_grid(const WallSpec& w) {
  WallGrid g;
  g.u = {w.u_min_m, w.u_max_m};
  g.z = {w.z_min_m, w.z_max_m};
  for (const WallOpening& o : w.openings) {
    g.u.insert(g.u.end(), {o.u_min_m, o.u_max_m});
    g.z.insert(g.z.end(), {o.z_min_m, o.z_max_m});
  }
  for (auto* axis : {&g.u, &g.z}) {
    std::sort(axis->begin(), axis->end());
    axis->erase(std::unique(axis->begin(), axis->end()), axis->end());
  }
  g.solid.assign(g.cells_u() * g.cells_z(), 1);
  for (std::size_t j = 0; j < g.cells_z(); ++j) {
    const double zc = 0.5 * (g.z[j] + g.z[j + 1]);
    for (std::size_t i = 0; i < g.cells_u(); ++i) {
      const double uc = 0.5 * (g.u[i] + g.u[i + 1]);
      for (const WallOpening& o : w.openings) {
        if (uc > o.u_min_m && uc < o.u_max_m && zc > o.z_min_m && zc < o.z_max_m) {
          g.solid[j * g.cells_u() + i] = 0;
          break;
        }
      }
    }
  }
  return g;
}

// Wall coordinates (u along the wall, p across it, z up) to world.
core::Vec3 wall_point(WallAxis axis, double u, double p, double z) {
  return axis == WallAxis::kX ? core::Vec3(u, p, z) : core::Vec3(p, u, z);
}
core::Vec3 along_axis(WallAxis axis) {
  return axis == WallAxis::kX ? core::Vec3::UnitX() : core::Vec3::UnitY();
}
core::Vec3 across_axis(WallAxis axis) {
  return axis == WallAxis::kX ? core::Vec3::UnitY() : core::Vec3::UnitX();
}

bool overlaps(double a0, double a1, double b0, double b1) { return a0 < b1 && b0 < a1; }

}  // namespace

std::vector<double> detail::sample_room_widths(std::mt19937_64& rng, double length, double lo,
                                               double hi) {
  const auto n_lo = static_cast<std::int64_t>(std::ceil(length / hi - 1e-9));
  const auto n_hi = static_cast<std::int64_t>(std::floor(length / lo + 1e-9));
  const auto n_mid = static_cast<std::int64_t>(std::llround(length / (0.5 * (lo + hi))));
  const std::int64_t n = std::clamp(n_mid + uniform_int(rng, -1, 1), n_lo, n_hi);
  const double slack = length - static_cast<double>(n) * lo;
  std::vector<double> widths(static_cast<std::size_t>(n));
  // A uniform point on the simplex spreads the slack; redraw if a room would
  // come out wider than hi (bounded tries, then equal widths).
  for (int attempt = 0; attempt < 64; ++attempt) {
    double sum = 0.0;
    for (double& w : widths) {
      w = -std::log(1.0 - uniform01(rng));
      sum += w;
    }
    bool fits = true;
    for (double& w : widths) {
      w = lo + slack * w / sum;
      fits = fits && w <= hi;
    }
    if (fits) return widths;
  }
  std::fill(widths.begin(), widths.end(), length / static_cast<double>(n));
  return widths;
}

void append_box(core::TriangleMesh& mesh, const core::Vec3& min_corner,
                const core::Vec3& max_corner, Facing facing) {
  require(min_corner.allFinite() && max_corner.allFinite() &&
              (max_corner - min_corner).minCoeff() > 0.0,
          "append_box needs finite corners with min_corner < max_corner on every axis");
  const double sign = facing == Facing::kOutward ? 1.0 : -1.0;
  MeshBuilder b(mesh);
  const core::Vec3& lo = min_corner;
  const core::Vec3& hi = max_corner;
  auto corner = [&](int x, int y, int z) {
    return core::Vec3(x != 0 ? hi.x() : lo.x(), y != 0 ? hi.y() : lo.y(), z != 0 ? hi.z() : lo.z());
  };
  const core::Vec3 ex = core::Vec3::UnitX();
  const core::Vec3 ey = core::Vec3::UnitY();
  const core::Vec3 ez = core::Vec3::UnitZ();
  b.quad(corner(0, 0, 0), corner(0, 1, 0), corner(0, 1, 1), corner(0, 0, 1), -sign * ex);
  b.quad(corner(1, 0, 0), corner(1, 1, 0), corner(1, 1, 1), corner(1, 0, 1), sign * ex);
  b.quad(corner(0, 0, 0), corner(1, 0, 0), corner(1, 0, 1), corner(0, 0, 1), -sign * ey);
  b.quad(corner(0, 1, 0), corner(1, 1, 0), corner(1, 1, 1), corner(0, 1, 1), sign * ey);
  b.quad(corner(0, 0, 0), corner(1, 0, 0), corner(1, 1, 0), corner(0, 1, 0), -sign * ez);
  b.quad(corner(0, 0, 1), corner(1, 0, 1), corner(1, 1, 1), corner(0, 1, 1), sign * ez);
}

void append_wall_rectangle(core::TriangleMesh& mesh, const WallSpec& wall, WallSide side) {
  check_wall(wall);
  const WallGrid g = make_grid(wall);
  const core::Vec3 normal = (side == WallSide::kPositive ? 1.0 : -1.0) * across_axis(wall.axis);
  const double p = wall.offset_m;
  MeshBuilder b(mesh);
  for (std::size_t j = 0; j < g.cells_z(); ++j) {
    for (std::size_t i = 0; i < g.cells_u(); ++i) {
      if (!g.at(static_cast<std::ptrdiff_t>(i), static_cast<std::ptrdiff_t>(j))) continue;
      b.quad(wall_point(wall.axis, g.u[i], p, g.z[j]), wall_point(wall.axis, g.u[i + 1], p, g.z[j]),
             wall_point(wall.axis, g.u[i + 1], p, g.z[j + 1]),
             wall_point(wall.axis, g.u[i], p, g.z[j + 1]), normal);
    }
  }
}

void append_thick_wall(core::TriangleMesh& mesh, const WallSpec& wall, double thickness_m) {
  check_wall(wall);
  require(std::isfinite(thickness_m) && thickness_m > 0.0, "wall thickness_m must be > 0");
  const WallGrid g = make_grid(wall);
  const WallAxis ax = wall.axis;
  const core::Vec3 eu = along_axis(ax);
  const core::Vec3 ep = across_axis(ax);
  const core::Vec3 ez = core::Vec3::UnitZ();
  const double p0 = wall.offset_m - 0.5 * thickness_m;
  const double p1 = wall.offset_m + 0.5 * thickness_m;
  const auto nu = static_cast<std::ptrdiff_t>(g.cells_u());
  const auto nz = static_cast<std::ptrdiff_t>(g.cells_z());
  MeshBuilder b(mesh);
  auto pt = [&](std::ptrdiff_t i, double p, std::ptrdiff_t j) {
    return wall_point(ax, g.u[static_cast<std::size_t>(i)], p, g.z[static_cast<std::size_t>(j)]);
  };
  // The two faces.
  for (std::ptrdiff_t j = 0; j < nz; ++j) {
    for (std::ptrdiff_t i = 0; i < nu; ++i) {
      if (!g.at(i, j)) continue;
      b.quad(pt(i, p1, j), pt(i + 1, p1, j), pt(i + 1, p1, j + 1), pt(i, p1, j + 1), ep);
      b.quad(pt(i, p0, j), pt(i + 1, p0, j), pt(i + 1, p0, j + 1), pt(i, p0, j + 1), -ep);
    }
  }
  // Across the thickness wherever solid meets empty: jambs and end caps...
  for (std::ptrdiff_t j = 0; j < nz; ++j) {
    for (std::ptrdiff_t i = 0; i <= nu; ++i) {
      const bool before = g.at(i - 1, j);
      if (before == g.at(i, j)) continue;
      b.quad(pt(i, p0, j), pt(i, p1, j), pt(i, p1, j + 1), pt(i, p0, j + 1), before ? eu : -eu);
    }
  }
  // ...and lintels, sills, top and bottom caps.
  for (std::ptrdiff_t j = 0; j <= nz; ++j) {
    for (std::ptrdiff_t i = 0; i < nu; ++i) {
      const bool below = g.at(i, j - 1);
      if (below == g.at(i, j)) continue;
      b.quad(pt(i, p0, j), pt(i + 1, p0, j), pt(i + 1, p1, j), pt(i, p1, j), below ? ez : -ez);
    }
  }
}

namespace {

// A box seen in the frame of an uphill direction: u runs uphill over [0, run],
// v across it over [0, span]; world() maps (u, v, z) back.
struct UphillFrame {
  core::Vec3 lo;
  core::Vec3 hi;
  Uphill uphill;

  bool along_x() const { return uphill == Uphill::kPlusX || uphill == Uphill::kMinusX; }
  double run() const { return along_x() ? hi.x() - lo.x() : hi.y() - lo.y(); }
  double span() const { return along_x() ? hi.y() - lo.y() : hi.x() - lo.x(); }
  core::Vec3 world(double u, double v, double z) const {
    switch (uphill) {
      case Uphill::kPlusX:
        return {lo.x() + u, lo.y() + v, z};
      case Uphill::kMinusX:
        return {hi.x() - u, lo.y() + v, z};
      case Uphill::kPlusY:
        return {lo.x() + v, lo.y() + u, z};
      case Uphill::kMinusY:
        return {lo.x() + v, hi.y() - u, z};
    }
    return {u, v, z};
  }
};

}  // namespace

void append_ramp(core::TriangleMesh& mesh, const core::Vec3& min_corner,
                 const core::Vec3& max_corner, Uphill uphill) {
  require(min_corner.allFinite() && max_corner.allFinite() &&
              (max_corner - min_corner).minCoeff() > 0.0,
          "append_ramp needs finite corners with min_corner < max_corner on every axis");
  const UphillFrame f{min_corner, max_corner, uphill};
  const double run = f.run();
  const double span = f.span();
  const double z0 = min_corner.z();
  const double z1 = max_corner.z();
  const core::Vec3 centre = f.world(0.5 * run, 0.5 * span, 0.5 * (z0 + z1));
  MeshBuilder b(mesh);
  const core::Vec3 a0 = f.world(0.0, 0.0, z0);
  const core::Vec3 a1 = f.world(0.0, span, z0);
  const core::Vec3 b0 = f.world(run, 0.0, z0);
  const core::Vec3 b1 = f.world(run, span, z0);
  const core::Vec3 c0 = f.world(run, 0.0, z1);
  const core::Vec3 c1 = f.world(run, span, z1);
  // Each face is wound to point away from the wedge's centroid side.
  auto away = [&](const core::Vec3& on_face, const core::Vec3& normal_guess) {
    return (on_face - centre).dot(normal_guess) >= 0.0 ? normal_guess : -normal_guess;
  };
  b.quad(a0, b0, b1, a1, -core::Vec3::UnitZ());                           // bottom
  b.quad(b0, b1, c1, c0, away(b0, (b0 - a0).normalized()));               // back
  const core::Vec3 slope_normal = (c0 - a0).cross(a1 - a0).normalized();  // top
  b.quad(a0, c0, c1, a1, slope_normal.z() > 0.0 ? slope_normal : -slope_normal);
  b.triangle(a0, b0, c0, away(a0, (a0 - a1).normalized()));  // sides
  b.triangle(a1, b1, c1, away(a1, (a1 - a0).normalized()));
}

void append_stairs(core::TriangleMesh& mesh, const core::Vec3& min_corner,
                   const core::Vec3& max_corner, int steps, Uphill uphill) {
  require(min_corner.allFinite() && max_corner.allFinite() &&
              (max_corner - min_corner).minCoeff() > 0.0 && steps >= 1,
          "append_stairs needs finite corners with min_corner < max_corner on every axis and "
          "steps >= 1");
  const UphillFrame f{min_corner, max_corner, uphill};
  const double tread = f.run() / steps;
  const double riser = (max_corner.z() - min_corner.z()) / steps;
  for (int k = 0; k < steps; ++k) {
    const double u0 = tread * k;
    const double u1 = k + 1 == steps ? f.run() : tread * (k + 1);
    const double top = k + 1 == steps ? max_corner.z() : min_corner.z() + riser * (k + 1);
    const core::Vec3 p = f.world(u0, 0.0, min_corner.z());
    const core::Vec3 q = f.world(u1, f.span(), top);
    append_box(mesh, p.cwiseMin(q), p.cwiseMax(q));
  }
}

void append_slab(core::TriangleMesh& mesh, const SlabSpec& slab) {
  require(std::isfinite(slab.x_min_m) && std::isfinite(slab.x_max_m) &&
              slab.x_min_m < slab.x_max_m && std::isfinite(slab.y_min_m) &&
              std::isfinite(slab.y_max_m) && slab.y_min_m < slab.y_max_m &&
              std::isfinite(slab.z_min_m) && std::isfinite(slab.z_max_m) &&
              slab.z_min_m < slab.z_max_m,
          "slab needs finite x, y and z ranges with min < max");
  // The slab's x-y rectangle is cut like a wall's u-z rectangle.
  WallSpec plan{WallAxis::kX, 0.0, slab.x_min_m, slab.x_max_m, slab.y_min_m, slab.y_max_m, {}};
  for (std::size_t k = 0; k < slab.openings.size(); ++k) {
    const SlabOpening& o = slab.openings[k];
    require(o.x_min_m < o.x_max_m && o.y_min_m < o.y_max_m && o.x_min_m >= slab.x_min_m &&
                o.x_max_m <= slab.x_max_m && o.y_min_m >= slab.y_min_m && o.y_max_m <= slab.y_max_m,
            "slab opening " + std::to_string(k) +
                " must be a non-empty rectangle inside the slab");  // NaN fails too
    plan.openings.push_back(WallOpening{o.x_min_m, o.x_max_m, o.y_min_m, o.y_max_m});
  }
  const WallGrid g = make_grid(plan);
  const auto nx = static_cast<std::ptrdiff_t>(g.cells_u());
  const auto ny = static_cast<std::ptrdiff_t>(g.cells_z());
  const double z0 = slab.z_min_m;
  const double z1 = slab.z_max_m;
  const core::Vec3 ex = core::Vec3::UnitX();
  const core::Vec3 ey = core::Vec3::UnitY();
  const core::Vec3 ez = core::Vec3::UnitZ();
  MeshBuilder b(mesh);
  auto pt = [&](std::ptrdiff_t i, std::ptrdiff_t j, double z) {
    return core::Vec3(g.u[static_cast<std::size_t>(i)], g.z[static_cast<std::size_t>(j)], z);
  };
  for (std::ptrdiff_t j = 0; j < ny; ++j) {
    for (std::ptrdiff_t i = 0; i < nx; ++i) {
      if (!g.at(i, j)) continue;
      b.quad(pt(i, j, z1), pt(i + 1, j, z1), pt(i + 1, j + 1, z1), pt(i, j + 1, z1), ez);
      b.quad(pt(i, j, z0), pt(i + 1, j, z0), pt(i + 1, j + 1, z0), pt(i, j + 1, z0), -ez);
    }
  }
  // Sides wherever solid meets empty: across x...
  for (std::ptrdiff_t j = 0; j < ny; ++j) {
    for (std::ptrdiff_t i = 0; i <= nx; ++i) {
      const bool before = g.at(i - 1, j);
      if (before == g.at(i, j)) continue;
      b.quad(pt(i, j, z0), pt(i, j + 1, z0), pt(i, j + 1, z1), pt(i, j, z1), before ? ex : -ex);
    }
  }
  // ...and across y.
  for (std::ptrdiff_t j = 0; j <= ny; ++j) {
    for (std::ptrdiff_t i = 0; i < nx; ++i) {
      const bool before = g.at(i, j - 1);
      if (before == g.at(i, j)) continue;
      b.quad(pt(i, j, z0), pt(i + 1, j, z0), pt(i + 1, j, z1), pt(i, j, z1), before ? ey : -ey);
    }
  }
}

void append_stair_flight(core::TriangleMesh& mesh, const StairFlightSpec& f) {
  require(f.foot_m.allFinite(), "stair flight foot_m must be finite");
  require(f.direction.allFinite() && f.direction.z() == 0.0 && f.direction.norm() > 0.0,
          "stair flight direction must be horizontal and non-zero");
  require(f.width_m > 0.0 && f.width_m <= 100.0, "stair flight width_m must be in (0, 100]");
  require(f.riser_count >= 2 && f.riser_count <= 1000,
          "stair flight riser_count must be in [2, 1000]");
  require(f.riser_m > 0.0 && f.riser_m <= 2.0, "stair flight riser_m must be in (0, 2]");
  require(f.tread_m > 0.0 && f.tread_m <= 5.0, "stair flight tread_m must be in (0, 5]");
  require(f.soffit_thickness_m > 0.0 && f.soffit_thickness_m <= 10.0,
          "stair flight soffit_thickness_m must be in (0, 10]");
  const core::Vec3 along = f.direction.normalized();
  const core::Vec3 across = core::Vec3::UnitZ().cross(along);
  const core::Vec3 up = core::Vec3::UnitZ();
  const core::Vec3 half_width = 0.5 * f.width_m * across;
  for (int i = 1; i < f.riser_count; ++i) {
    const double u0 = (i - 1) * f.tread_m;
    const double u1 = i * f.tread_m;
    const double top = i * f.riser_m;
    // Soffit plane: the pitch line through the nosings, lowered by riser + thickness.
    const double bottom0 = (i - 1) * f.riser_m - f.soffit_thickness_m;
    const double bottom1 = i * f.riser_m - f.soffit_thickness_m;
    auto p = [&](double u, double z, double side) {
      return core::Vec3(f.foot_m + u * along + z * up + side * half_width);
    };
    // Its own builder per step: neighbouring steps touch but share no vertices,
    // so each step is a closed solid on its own.
    MeshBuilder b(mesh);
    const core::Vec3 a0 = p(u0, bottom0, -1.0), a1 = p(u0, bottom0, 1.0);  // front, low
    const core::Vec3 b0 = p(u0, top, -1.0), b1 = p(u0, top, 1.0);          // front, high
    const core::Vec3 c0 = p(u1, top, -1.0), c1 = p(u1, top, 1.0);          // back, high
    const core::Vec3 d0 = p(u1, bottom1, -1.0), d1 = p(u1, bottom1, 1.0);  // back, low
    const core::Vec3 soffit_normal = (along * f.riser_m - up * f.tread_m).normalized();
    b.quad(b0, c0, c1, b1, up);             // tread
    b.quad(a0, a1, b1, b0, -along);         // riser
    b.quad(d0, c0, c1, d1, along);          // back
    b.quad(a0, d0, d1, a1, soffit_normal);  // soffit
    b.quad(a0, b0, c0, d0, -across);        // sides
    b.quad(a1, b1, c1, d1, across);
  }
}

core::Status validate(const OfficeFloorOptions& o) {
  const detail::OptionRange ranges[] = {
      {"length_m", o.length_m, 10.0, 1000.0},
      {"width_m", o.width_m, 8.0, 1000.0},
      {"ceiling_height_m", o.ceiling_height_m, 0.6, 20.0},
      {"slab_thickness_m", o.slab_thickness_m, 1e-3, 5.0},
      {"outer_wall_thickness_m", o.outer_wall_thickness_m, 0.05, 1.0},
      {"min_wall_thickness_m", o.min_wall_thickness_m, 0.05, 1.0},
      {"max_wall_thickness_m", o.max_wall_thickness_m, 0.05, 1.0},
      {"corridor_width_m", o.corridor_width_m, 0.8, 20.0},
      {"max_corridor_offset_m", o.max_corridor_offset_m, 0.0, 100.0},
      {"min_room_width_m", o.min_room_width_m, 1.0, 100.0},
      {"max_room_width_m", o.max_room_width_m, 1.0, 100.0},
      {"min_door_width_m", o.min_door_width_m, 0.3, 10.0},
      {"max_door_width_m", o.max_door_width_m, 0.3, 10.0},
      {"door_height_m", o.door_height_m, 0.5, 20.0},
      {"path_height_m", o.path_height_m, 1e-3, 20.0},
      {"path_spacing_m", o.path_spacing_m, 0.05, 100.0},
  };
  if (auto st = detail::check_ranges(ranges); !st) return st;
  if (o.max_clutter_per_room < 0 || o.max_clutter_per_room > 100) {
    return bad_option("max_clutter_per_room",
                      "must be in [0, 100], got " + std::to_string(o.max_clutter_per_room));
  }
  if (o.max_wall_thickness_m < o.min_wall_thickness_m) {
    return bad_option("max_wall_thickness_m", "must be >= min_wall_thickness_m");
  }
  if (o.max_room_width_m < o.min_room_width_m) {
    return bad_option("max_room_width_m", "must be >= min_room_width_m");
  }
  if (o.max_door_width_m < o.min_door_width_m) {
    return bad_option("max_door_width_m", "must be >= min_door_width_m");
  }
  if (o.door_height_m > o.ceiling_height_m - 0.1) {
    return bad_option("door_height_m", "must be at most ceiling_height_m - 0.1");
  }
  if (o.path_height_m >= o.ceiling_height_m) {
    return bad_option("path_height_m", "must be below ceiling_height_m");
  }
  const double inner_length = o.length_m - 2.0 * o.outer_wall_thickness_m;
  if (std::ceil(inner_length / o.max_room_width_m - 1e-9) >
      std::floor(inner_length / o.min_room_width_m + 1e-9)) {
    return bad_option("min_room_width_m",
                      "and max_room_width_m admit no whole number of rooms along length_m");
  }
  if (o.max_door_width_m + 2.0 * kDoorMarginM > o.min_room_width_m - o.max_wall_thickness_m) {
    return bad_option("max_door_width_m",
                      "plus 0.6 m of margin must fit in min_room_width_m less a wall");
  }
  const double min_depth = 0.5 * o.width_m - o.max_corridor_offset_m - 0.5 * o.corridor_width_m -
                           o.max_wall_thickness_m - o.outer_wall_thickness_m;
  if (min_depth < kMinRoomDepthM) {
    return bad_option("width_m", "leaves rooms shallower than 2 m beside the corridor (check " +
                                     std::string("corridor_width_m and max_corridor_offset_m)"));
  }
  return core::Ok{};
}

OfficeFloor make_office_floor(const OfficeFloorOptions& o, std::uint64_t seed) {
  if (const core::Status s = validate(o); !s.ok()) {
    throw std::invalid_argument("make_office_floor: " + s.error().message);
  }
  std::mt19937_64 rng(seed);
  const double len = o.length_m;
  const double wid = o.width_m;
  const double height = o.ceiling_height_m;
  const double outer = o.outer_wall_thickness_m;
  auto wall_thickness = [&]() {
    return uniform(rng, o.min_wall_thickness_m, o.max_wall_thickness_m);
  };

  OfficeFloor f;
  core::TriangleMesh& mesh = f.mesh;
  append_box(mesh, {0.0, 0.0, -o.slab_thickness_m}, {len, wid, 0.0});
  append_box(mesh, {0.0, 0.0, height}, {len, wid, height + o.slab_thickness_m});
  for (const auto& [axis, offset, u_max] : {std::tuple{WallAxis::kX, 0.5 * outer, len},
                                            std::tuple{WallAxis::kX, wid - 0.5 * outer, len},
                                            std::tuple{WallAxis::kY, 0.5 * outer, wid},
                                            std::tuple{WallAxis::kY, len - 0.5 * outer, wid}}) {
    append_thick_wall(mesh, WallSpec{axis, offset, 0.0, u_max, 0.0, height, {}}, outer);
  }

  const double corridor_y =
      0.5 * wid + uniform(rng, -o.max_corridor_offset_m, o.max_corridor_offset_m);
  const double half_corridor = 0.5 * o.corridor_width_m;
  f.corridor_min = core::Vec3(outer, corridor_y - half_corridor, 0.0);
  f.corridor_max = core::Vec3(len - outer, corridor_y + half_corridor, height);

  for (const bool north : {false, true}) {
    const double t_corridor = wall_thickness();
    const double side = north ? 1.0 : -1.0;  // from the corridor towards this row
    const double wall_y = corridor_y + side * (half_corridor + 0.5 * t_corridor);
    // The room's free depth, and the partitions' run: from the corridor wall's
    // centre plane into the outer wall's, so their ends are buried in both.
    const double room_y0 = north ? wall_y + 0.5 * t_corridor : outer;
    const double room_y1 = north ? wid - outer : wall_y - 0.5 * t_corridor;
    const double part_u0 = north ? wall_y : 0.5 * outer;
    const double part_u1 = north ? wid - 0.5 * outer : wall_y;

    const std::vector<double> widths =
        sample_room_widths(rng, len - 2.0 * outer, o.min_room_width_m, o.max_room_width_m);
    const std::size_t n = widths.size();
    std::vector<double> bound(n + 1, outer);  // partition centres; outer wall faces at the ends
    std::vector<double> thick(n + 1, 0.0);
    for (std::size_t k = 1; k < n; ++k) {
      bound[k] = bound[k - 1] + widths[k - 1];
      thick[k] = wall_thickness();
      append_thick_wall(mesh, WallSpec{WallAxis::kY, bound[k], part_u0, part_u1, 0.0, height, {}},
                        thick[k]);
    }
    bound[n] = len - outer;

    WallSpec corridor_wall{WallAxis::kX, wall_y, 0.5 * outer, len - 0.5 * outer, 0.0, height, {}};
    for (std::size_t k = 0; k < n; ++k) {
      const double x0 = bound[k] + 0.5 * thick[k];
      const double x1 = bound[k + 1] - 0.5 * thick[k + 1];
      const std::size_t room_index = f.rooms.size();
      f.rooms.push_back(OfficeRoom{{x0, room_y0, 0.0}, {x1, room_y1, height}});

      const double door_w = uniform(rng, o.min_door_width_m, o.max_door_width_m);
      const double door_x =
          uniform(rng, x0 + kDoorMarginM + 0.5 * door_w, x1 - kDoorMarginM - 0.5 * door_w);
      corridor_wall.openings.push_back(
          WallOpening{door_x - 0.5 * door_w, door_x + 0.5 * door_w, 0.0, o.door_height_m});
      f.doors.push_back(OfficeDoor{{door_x, wall_y, 0.5 * o.door_height_m},
                                   {0.0, side, 0.0},
                                   door_w,
                                   o.door_height_m,
                                   t_corridor,
                                   room_index});

      // Clutter: boxes on the floor, apart from each other and from the door.
      const double clear_x0 = door_x - 0.5 * door_w - kDoorMarginM;
      const double clear_x1 = door_x + 0.5 * door_w + kDoorMarginM;
      const double clear_y0 = north ? room_y0 : room_y1 - kDoorClearanceM;
      const double clear_y1 = north ? room_y0 + kDoorClearanceM : room_y1;
      std::vector<std::array<double, 4>> placed;  // x0, x1, y0, y1
      const std::int64_t boxes = uniform_int(rng, 0, o.max_clutter_per_room);
      for (std::int64_t c = 0; c < boxes; ++c) {
        for (int attempt = 0; attempt < 20; ++attempt) {
          const double sx = uniform(rng, 0.4, 1.6);
          const double sy = uniform(rng, 0.4, 1.6);
          const double sz = uniform(rng, 0.4, 1.8);
          if (sx > x1 - x0 - 0.2 || sy > room_y1 - room_y0 - 0.2) continue;
          const double bx = uniform(rng, x0 + 0.1, x1 - 0.1 - sx);
          const double by = uniform(rng, room_y0 + 0.1, room_y1 - 0.1 - sy);
          if (overlaps(bx, bx + sx, clear_x0, clear_x1) &&
              overlaps(by, by + sy, clear_y0, clear_y1)) {
            continue;
          }
          const bool collides = std::any_of(placed.begin(), placed.end(), [&](const auto& p) {
            return overlaps(bx - 0.2, bx + sx + 0.2, p[0], p[1]) &&
                   overlaps(by - 0.2, by + sy + 0.2, p[2], p[3]);
          });
          if (collides) continue;
          append_box(mesh, {bx, by, 0.0}, {bx + sx, by + sy, sz});
          placed.push_back({bx, bx + sx, by, by + sy});
          break;
        }
      }
    }
    append_thick_wall(mesh, corridor_wall, t_corridor);
  }

  const double path_x0 = outer + 0.5;
  const double path_x1 = len - outer - 0.5;
  const auto steps = static_cast<std::size_t>(std::floor((path_x1 - path_x0) / o.path_spacing_m));
  for (std::size_t k = 0; k <= steps; ++k) {
    f.corridor_path.emplace_back(path_x0 + o.path_spacing_m * static_cast<double>(k), corridor_y,
                                 o.path_height_m);
  }
  if (f.corridor_path.back().x() < path_x1 - 1e-9) {
    f.corridor_path.emplace_back(path_x1, corridor_y, o.path_height_m);
  }
  f.bounds_min = core::Vec3(0.0, 0.0, -o.slab_thickness_m);
  f.bounds_max = core::Vec3(len, wid, height + o.slab_thickness_m);
  return f;
}

}  // namespace sightline::sim
