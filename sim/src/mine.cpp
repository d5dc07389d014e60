#include "sightline/sim/mine.h"
#include "generator_common.h"
#include "sightline/core/hash.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sightline/sim/random.h"

namespace sightline::sim {

using detail::bad_option;
using detail::in_closed;
using detail::sample_room_widths;

namespace {

using core::splitmix64;
using core::Vec3;

constexpr double kChamberMarginM = 0.5;    // a chamber's radius beyond its widest tunnel
constexpr double kMinWallHeightM = 1.8;    // an arch springs no lower than this
constexpr double kRoughFloorClearM = 0.3;  // no roughness below this height...
constexpr double kRoughFullM = 1.0;        // ...and full roughness above this one
constexpr double kLandmarkHeightM = 1.0;
constexpr double kRampLandmarkSetbackM = 0.5;
constexpr double kStartSpacingM = 1.5;
constexpr double kMaxCells = 6e7;
constexpr double kSpurJitterRad = 15.0 * std::numbers::pi / 180.0;

double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }

// ---------------------------------------------------------------------------
// Cross-sections and the solids of tunnels and nodes.
// ---------------------------------------------------------------------------

// A profile in (c, v): c across (|c| <= half_w), v up from the floor.
struct Shape {
  double half_w = 1.0;
  double height = 1.0;
  bool arched = false;
  double wall_h = 1.0;     // where the arch springs
  double arch_rise = 0.0;  // crown above wall_h
};

Shape make_shape(double width, double height, bool arched) {
  Shape s;
  s.half_w = 0.5 * width;
  s.height = height;
  const double rise = std::min(s.half_w, height - kMinWallHeightM);
  s.arched = arched && rise >= 0.1;
  s.arch_rise = s.arched ? rise : 0.0;
  s.wall_h = height - s.arch_rise;
  return s;
}

// Signed distance (negative inside) to the profile region; exact for the
// rectangle, a scaled approximation on the arch, exactly -v over the floor
// away from the walls.
double profile_sdf(const Shape& s, double c, double v) {
  const double hb = 0.5 * s.wall_h;
  const double qx = std::abs(c) - s.half_w;
  const double qy = std::abs(v - hb) - hb;
  const double outside = std::hypot(std::max(qx, 0.0), std::max(qy, 0.0));
  double d = outside + std::min(std::max(qx, qy), 0.0);
  if (s.arched) {
    const double ex = c / s.half_w;
    const double ey = (v - s.wall_h) / s.arch_rise;
    const double e = (std::sqrt(ex * ex + ey * ey) - 1.0) * std::min(s.half_w, s.arch_rise);
    d = std::min(d, e);
  }
  return std::max(d, -v);  // nothing below the floor
}

// One solid of the union: a tunnel (the profile swept from a to b, its floor
// flat over flat_a / flat_b at the ends and planar between) or a node (the
// profile turned about the vertical through a).
struct Solid {
  bool node = false;
  Vec3 a = Vec3::Zero();
  Vec3 b = Vec3::Zero();
  double dir_x = 1.0, dir_y = 0.0;  // unit plan direction a -> b
  double length = 0.0;              // plan length
  double flat_a = 0.0, flat_b = 0.0;
  Shape shape;
  Vec3 box_min = Vec3::Zero();
  Vec3 box_max = Vec3::Zero();
};

// Distance to the solid, and the height above its floor at p.
double solid_sdf(const Solid& s, const Vec3& p, double& v) {
  const double dx = p.x() - s.a.x();
  const double dy = p.y() - s.a.y();
  if (s.node) {
    v = p.z() - s.a.z();
    return profile_sdf(s.shape, std::hypot(dx, dy), v);
  }
  const double along = dx * s.dir_x + dy * s.dir_y;
  const double across = -dx * s.dir_y + dy * s.dir_x;
  double floor = s.a.z();
  if (along >= s.length - s.flat_b) {
    floor = s.b.z();
  } else if (along > s.flat_a) {
    floor += (s.b.z() - s.a.z()) * (along - s.flat_a) / (s.length - s.flat_a - s.flat_b);
  }
  v = p.z() - floor;
  return std::max(profile_sdf(s.shape, across, v), std::max(-along, along - s.length));
}

// ---------------------------------------------------------------------------
// Seeded value noise (two octaves), |noise| <= 1.
// ---------------------------------------------------------------------------

double lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint64_t seed) {
  std::uint64_t h = seed;
  h = splitmix64(h ^ static_cast<std::uint64_t>(x));
  h = splitmix64(h ^ static_cast<std::uint64_t>(y));
  h = splitmix64(h ^ static_cast<std::uint64_t>(z));
  return static_cast<double>(h >> 11) * 0x1.0p-52 - 1.0;
}

double value_noise(const Vec3& q, std::uint64_t seed) {
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const auto ix = static_cast<std::int64_t>(fx);
  const auto iy = static_cast<std::int64_t>(fy);
  const auto iz = static_cast<std::int64_t>(fz);
  auto fade = [](double t) { return t * t * (3.0 - 2.0 * t); };
  const double tx = fade(q.x() - fx), ty = fade(q.y() - fy), tz = fade(q.z() - fz);
  double acc = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int cx = c & 1, cy = (c >> 1) & 1, cz = (c >> 2) & 1;
    const double weight =
        (cx != 0 ? tx : 1.0 - tx) * (cy != 0 ? ty : 1.0 - ty) * (cz != 0 ? tz : 1.0 - tz);
    acc += weight * lattice(ix + cx, iy + cy, iz + cz, seed);
  }
  return acc;
}

double roughness(const Vec3& p, double wavelength, std::uint64_t seed) {
  const Vec3 q = p / wavelength;
  return (value_noise(q, seed) + 0.5 * value_noise(2.0 * q + Vec3(17.3, 5.1, 9.7), seed + 1)) / 1.5;
}

// ---------------------------------------------------------------------------
// Surface nets over a dense grid of signed distances.
// ---------------------------------------------------------------------------

struct Grid {
  Vec3 origin = Vec3::Zero();
  double cell = 1.0;
  std::size_t nx = 0, ny = 0, nz = 0;
  std::vector<float> f;  // > 0 rock, < 0 free space

  std::size_t at(std::size_t i, std::size_t j, std::size_t k) const {
    return (k * ny + j) * nx + i;
  }
  Vec3 point(std::size_t i, std::size_t j, std::size_t k) const {
    return origin +
           cell * Vec3(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
  }
};

bool is_free(float v) { return v < 0.0f; }

// A face of the grid whose diagonal corners agree and neighbouring ones differ
// would give a non-manifold edge. Turning its rock corner nearest the surface
// into free space removes the ambiguity (it erodes a sliver of rock thinner
// than a cell, and never adds an obstacle to the free space). Only ever
// carving makes the repair terminate: every flip removes a rock sample.
// Returns the number of corners flipped.
std::size_t resolve_saddles(Grid& g) {
  std::size_t flips = 0;
  const std::array<std::array<std::size_t, 3>, 3> axes_u{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  for (std::size_t k = 0; k + 1 < g.nz; ++k) {
    for (std::size_t j = 0; j + 1 < g.ny; ++j) {
      for (std::size_t i = 0; i + 1 < g.nx; ++i) {
        // Faces spanned by axis pairs (x, y), (y, z), (z, x) at (i, j, k).
        for (std::size_t a = 0; a < 3; ++a) {
          const auto& u = axes_u[a];
          const auto& w = axes_u[(a + 1) % 3];
          const std::size_t c[4] = {g.at(i, j, k), g.at(i + u[0], j + u[1], k + u[2]),
                                    g.at(i + u[0] + w[0], j + u[1] + w[1], k + u[2] + w[2]),
                                    g.at(i + w[0], j + w[1], k + w[2])};
          const bool s0 = is_free(g.f[c[0]]), s1 = is_free(g.f[c[1]]);
          const bool s2 = is_free(g.f[c[2]]), s3 = is_free(g.f[c[3]]);
          if (!(s0 == s2 && s1 == s3 && s0 != s1)) continue;
          // The two rock corners are c[0], c[2] or c[1], c[3].
          const std::size_t r0 = s0 ? c[1] : c[0];
          const std::size_t r1 = s0 ? c[3] : c[2];
          g.f[g.f[r0] <= g.f[r1] ? r0 : r1] = -1e-6f;
          ++flips;
        }
      }
    }
  }
  return flips;
}

core::TriangleMesh surface_nets(const Grid& g) {
  core::TriangleMesh mesh;
  const std::size_t cx = g.nx - 1, cy = g.ny - 1, cz = g.nz - 1;
  std::vector<std::int32_t> vertex_of(cx * cy * cz, -1);
  auto cube = [&](std::size_t i, std::size_t j, std::size_t k) { return (k * cy + j) * cx + i; };
  static constexpr std::array<std::array<int, 2>, 12> kEdges{{{0, 1},
                                                              {2, 3},
                                                              {4, 5},
                                                              {6, 7},
                                                              {0, 2},
                                                              {1, 3},
                                                              {4, 6},
                                                              {5, 7},
                                                              {0, 4},
                                                              {1, 5},
                                                              {2, 6},
                                                              {3, 7}}};
  for (std::size_t k = 0; k < cz; ++k) {
    for (std::size_t j = 0; j < cy; ++j) {
      for (std::size_t i = 0; i < cx; ++i) {
        std::array<double, 8> v{};
        int free_count = 0;
        for (int c = 0; c < 8; ++c) {
          v[static_cast<std::size_t>(c)] = g.f[g.at(i + static_cast<std::size_t>(c & 1),
                                                    j + static_cast<std::size_t>((c >> 1) & 1),
                                                    k + static_cast<std::size_t>((c >> 2) & 1))];
          free_count += v[static_cast<std::size_t>(c)] < 0.0 ? 1 : 0;
        }
        if (free_count == 0 || free_count == 8) continue;
        Vec3 sum = Vec3::Zero();
        int crossings = 0;
        for (const auto& e : kEdges) {
          const double fa = v[static_cast<std::size_t>(e[0])];
          const double fb = v[static_cast<std::size_t>(e[1])];
          if ((fa < 0.0) == (fb < 0.0)) continue;
          const double t = fa / (fa - fb);
          const Vec3 pa(e[0] & 1, (e[0] >> 1) & 1, (e[0] >> 2) & 1);
          const Vec3 pb(e[1] & 1, (e[1] >> 1) & 1, (e[1] >> 2) & 1);
          sum += pa + t * (pb - pa);
          ++crossings;
        }
        if (mesh.vertices.size() >=
            static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max())) {
          throw std::length_error("mine mesh exceeds 2^31 vertices");
        }
        vertex_of[cube(i, j, k)] = static_cast<std::int32_t>(mesh.vertices.size());
        mesh.vertices.push_back(g.point(i, j, k) + g.cell * (sum / crossings));
      }
    }
  }
  auto emit = [&](std::array<std::int32_t, 4> q, bool flip) {
    if (flip) std::swap(q[1], q[3]);
    const Vec3& p0 = mesh.vertices[static_cast<std::size_t>(q[0])];
    const Vec3& p1 = mesh.vertices[static_cast<std::size_t>(q[1])];
    const Vec3& p2 = mesh.vertices[static_cast<std::size_t>(q[2])];
    const Vec3& p3 = mesh.vertices[static_cast<std::size_t>(q[3])];
    if ((p0 - p2).squaredNorm() <= (p1 - p3).squaredNorm()) {
      mesh.triangles.push_back({q[0], q[1], q[2]});
      mesh.triangles.push_back({q[0], q[2], q[3]});
    } else {
      mesh.triangles.push_back({q[0], q[1], q[3]});
      mesh.triangles.push_back({q[1], q[2], q[3]});
    }
  };
  // One quad per grid edge that crosses the surface, joining the four cubes
  // around it, wound counter-clockwise about +axis, then turned to face the
  // free end of the edge.
  for (std::size_t k = 0; k < g.nz; ++k) {
    for (std::size_t j = 0; j < g.ny; ++j) {
      for (std::size_t i = 0; i < g.nx; ++i) {
        const bool free_here = is_free(g.f[g.at(i, j, k)]);
        if (i + 1 < g.nx && j >= 1 && k >= 1 && j < cy && k < cz &&
            free_here != is_free(g.f[g.at(i + 1, j, k)])) {
          emit({vertex_of[cube(i, j - 1, k - 1)], vertex_of[cube(i, j, k - 1)],
                vertex_of[cube(i, j, k)], vertex_of[cube(i, j - 1, k)]},
               free_here);
        }
        if (j + 1 < g.ny && i >= 1 && k >= 1 && i < cx && k < cz &&
            free_here != is_free(g.f[g.at(i, j + 1, k)])) {
          emit({vertex_of[cube(i - 1, j, k - 1)], vertex_of[cube(i - 1, j, k)],
                vertex_of[cube(i, j, k)], vertex_of[cube(i, j, k - 1)]},
               free_here);
        }
        if (k + 1 < g.nz && i >= 1 && j >= 1 && i < cx && j < cy &&
            free_here != is_free(g.f[g.at(i, j, k + 1)])) {
          emit({vertex_of[cube(i - 1, j - 1, k)], vertex_of[cube(i, j - 1, k)],
                vertex_of[cube(i, j, k)], vertex_of[cube(i - 1, j, k)]},
               free_here);
        }
      }
    }
  }
  return mesh;
}

// ---------------------------------------------------------------------------
// The tunnel graph.
// ---------------------------------------------------------------------------

struct Layout {
  double gap_x = 0.0;     // east column of a level to west column of the next
  double level_dx = 0.0;  // level origin to the next level's origin
};

Layout make_layout(const MineOptions& m) {
  Layout l;
  const double max_radius = 0.5 * m.max_width_m + kChamberMarginM;
  l.gap_x = 2.0 * max_radius + m.level_drop_m / std::tan(deg_to_rad(m.ramp_slope_deg)) +
            2.0 * m.junction_jitter_m + 1.0;
  l.level_dx = (m.junction_columns - 1) * m.junction_spacing_m + l.gap_x;
  return l;
}

int outward_slots(const MineOptions& m) {
  // -y on the first row and +y on the last, on every level; -x on level 0's
  // west column except the portal's node; +x on the last level's east column.
  return m.level_count * 2 * m.junction_columns + (m.junction_rows - 1) + m.junction_rows;
}

// Conservative extent of the grid from the options alone.
Vec3 max_extent(const MineOptions& m) {
  const Layout l = make_layout(m);
  const double pad = m.max_width_m + m.wall_roughness_m + 2.0;
  const double x = m.portal_length_m + (m.level_count - 1) * l.level_dx +
                   (m.junction_columns - 1) * m.junction_spacing_m + 2.0 * m.junction_jitter_m +
                   m.max_dead_end_length_m + 2.0 * pad;
  const double y = (m.junction_rows - 1) * m.junction_spacing_m + 2.0 * m.junction_jitter_m +
                   2.0 * m.max_dead_end_length_m + 2.0 * pad;
  const double z = (m.level_count - 1) * m.level_drop_m + m.max_height_m + 2.0 * pad;
  return Vec3(x, y, z);
}

struct Edge {
  int a = 0;
  int b = 0;
  Shape shape;
  double width = 0.0;
  bool ramp = false;
};

}  // namespace

core::Status validate(const MineOptions& m) {
  const detail::OptionRange ranges[] = {
      {"level_drop_m", m.level_drop_m, 3.0, 30.0},
      {"junction_spacing_m", m.junction_spacing_m, 12.0, 60.0},
      {"junction_jitter_m", m.junction_jitter_m, 0.0, 12.0},
      {"ramp_slope_deg", m.ramp_slope_deg, 1e-3, 15.0},
      {"min_width_m", m.min_width_m, 2.0, 10.0},
      {"max_width_m", m.max_width_m, 2.0, 10.0},
      {"min_height_m", m.min_height_m, 2.0, 10.0},
      {"max_height_m", m.max_height_m, 2.0, 10.0},
      {"arched_fraction", m.arched_fraction, 0.0, 1.0},
      {"wall_roughness_m", m.wall_roughness_m, 0.0, 0.5},
      {"roughness_wavelength_m", m.roughness_wavelength_m, 0.5, 20.0},
      {"min_dead_end_length_m", m.min_dead_end_length_m, 5.0, 60.0},
      {"max_dead_end_length_m", m.max_dead_end_length_m, 5.0, 60.0},
      {"portal_length_m", m.portal_length_m, 15.0, 100.0},
      {"cell_size_m", m.cell_size_m, 0.1, 1.0},
  };
  if (auto st = detail::check_ranges(ranges); !st) return st;
  const struct {
    const char* name;
    int value;
    int lo;
    int hi;
  } counts[] = {
      {"level_count", m.level_count, 2, 4},
      {"junction_columns", m.junction_columns, 2, 5},
      {"junction_rows", m.junction_rows, 2, 5},
      {"ramps_per_level_pair", m.ramps_per_level_pair, 1, 2},
      {"dead_end_count", m.dead_end_count, 1, 32},
  };
  for (const auto& c : counts) {
    if (c.value < c.lo || c.value > c.hi) {
      return bad_option(c.name, "must be in [" + std::to_string(c.lo) + ", " +
                                    std::to_string(c.hi) + "], got " + std::to_string(c.value));
    }
  }
  if (m.max_width_m < m.min_width_m) return bad_option("max_width_m", "must be >= min_width_m");
  if (m.max_height_m < m.min_height_m) {
    return bad_option("max_height_m", "must be >= min_height_m");
  }
  if (m.max_dead_end_length_m < m.min_dead_end_length_m) {
    return bad_option("max_dead_end_length_m", "must be >= min_dead_end_length_m");
  }
  if (m.junction_jitter_m > 0.2 * m.junction_spacing_m) {
    return bad_option("junction_jitter_m", "must be at most 0.2 * junction_spacing_m");
  }
  if (m.junction_spacing_m < 2.0 * m.max_width_m + 2.0 * m.junction_jitter_m + 2.0) {
    return bad_option("junction_spacing_m",
                      "must be at least 2 * max_width_m + 2 * junction_jitter_m + 2");
  }
  if (m.min_dead_end_length_m < m.max_width_m + 2.0) {
    return bad_option("min_dead_end_length_m", "must be at least max_width_m + 2");
  }
  if (m.portal_length_m < m.max_width_m + 10.0) {
    return bad_option("portal_length_m", "must be at least max_width_m + 10 (room for the starts)");
  }
  if (m.cell_size_m > m.min_width_m / 6.0) {
    return bad_option("cell_size_m", "must be at most min_width_m / 6");
  }
  if (m.dead_end_count > outward_slots(m)) {
    return bad_option("dead_end_count",
                      "exceeds the grid's " + std::to_string(outward_slots(m)) + " outward slots");
  }
  const Vec3 extent = max_extent(m);
  if (extent.prod() / std::pow(m.cell_size_m, 3) > kMaxCells) {
    return bad_option("cell_size_m", "gives a grid of more than 6e7 cells for this network");
  }
  return core::Ok{};
}

Mine make_mine_with_graph(const MineOptions& m, std::uint64_t seed) {
  if (const core::Status s = validate(m); !s.ok()) {
    throw std::invalid_argument("make_mine: " + s.error().message);
  }
  std::mt19937_64 rng(seed);
  const Layout layout = make_layout(m);
  const int cols = m.junction_columns;
  const int rows = m.junction_rows;
  const int levels = m.level_count;

  Mine mine;
  std::vector<MineNode>& nodes = mine.nodes;
  std::vector<Edge> edges;
  auto add_node = [&](const Vec3& p, int level) {
    nodes.push_back(MineNode{p, level, 0, 0.0});
    return static_cast<int>(nodes.size()) - 1;
  };
  auto grid_node = [&](int level, int c, int r) { return (level * rows + r) * cols + c; };
  auto add_edge = [&](int a, int b, bool ramp) {
    Edge e;
    e.a = a;
    e.b = b;
    e.width = uniform(rng, m.min_width_m, m.max_width_m);
    const double height = uniform(rng, m.min_height_m, m.max_height_m);
    const bool arched = uniform01(rng) < m.arched_fraction;
    e.shape = make_shape(e.width, height, arched);
    e.ramp = ramp;
    edges.push_back(e);
  };

  // Junction grids, level by level.
  for (int level = 0; level < levels; ++level) {
    const double x0 = level * layout.level_dx;
    const double z = -level * m.level_drop_m;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const double jx = uniform(rng, -m.junction_jitter_m, m.junction_jitter_m);
        const double jy = uniform(rng, -m.junction_jitter_m, m.junction_jitter_m);
        add_node(Vec3(x0 + c * m.junction_spacing_m + jx, r * m.junction_spacing_m + jy, z), level);
      }
    }
  }
  // Where the ramps and the portal drive attach, decided first so that
  // dropping a grid edge below never leaves a node with a single tunnel.
  std::vector<std::vector<int>> ramp_rows(static_cast<std::size_t>(levels));
  for (int level = 0; level + 1 < levels; ++level) {
    ramp_rows[static_cast<std::size_t>(level)] = {0, rows - 1};
    if (m.ramps_per_level_pair == 1) {
      ramp_rows[static_cast<std::size_t>(level)] = {
          static_cast<int>(uniform_int(rng, 0, rows - 1))};
    }
  }
  const int portal_row = static_cast<int>(uniform_int(rng, 0, rows - 1));
  const int portal_base = grid_node(0, 0, portal_row);
  std::vector<int> degree(nodes.size(), 0);
  for (int level = 0; level + 1 < levels; ++level) {
    for (const int r : ramp_rows[static_cast<std::size_t>(level)]) {
      ++degree[static_cast<std::size_t>(grid_node(level, cols - 1, r))];
      ++degree[static_cast<std::size_t>(grid_node(level + 1, 0, r))];
    }
  }
  ++degree[static_cast<std::size_t>(portal_base)];

  for (int level = 0; level < levels; ++level) {
    std::vector<std::array<int, 2>> grid_edges;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        if (c + 1 < cols) {
          grid_edges.push_back({grid_node(level, c, r), grid_node(level, c + 1, r)});
        }
        if (r + 1 < rows) {
          grid_edges.push_back({grid_node(level, c, r), grid_node(level, c, r + 1)});
        }
      }
    }
    for (const auto& e : grid_edges) {
      ++degree[static_cast<std::size_t>(e[0])];
      ++degree[static_cast<std::size_t>(e[1])];
    }
    // Dropping one edge of a grid with two or more cells keeps it connected
    // and leaves a loop; only edges whose ends keep two tunnels or more.
    if ((cols - 1) * (rows - 1) >= 2 && uniform01(rng) < 0.5) {
      std::vector<std::size_t> droppable;
      for (std::size_t i = 0; i < grid_edges.size(); ++i) {
        if (degree[static_cast<std::size_t>(grid_edges[i][0])] >= 3 &&
            degree[static_cast<std::size_t>(grid_edges[i][1])] >= 3) {
          droppable.push_back(i);
        }
      }
      if (!droppable.empty()) {
        const std::size_t drop = droppable[static_cast<std::size_t>(
            uniform_int(rng, 0, static_cast<std::int64_t>(droppable.size()) - 1))];
        --degree[static_cast<std::size_t>(grid_edges[drop][0])];
        --degree[static_cast<std::size_t>(grid_edges[drop][1])];
        grid_edges.erase(grid_edges.begin() + static_cast<std::ptrdiff_t>(drop));
      }
    }
    for (const auto& e : grid_edges) add_edge(e[0], e[1], false);
  }
  // Ramps from each level's east column down to the next level's west column.
  std::vector<int> ramp_edges;
  for (int level = 0; level + 1 < levels; ++level) {
    for (const int r : ramp_rows[static_cast<std::size_t>(level)]) {
      ramp_edges.push_back(static_cast<int>(edges.size()));
      add_edge(grid_node(level, cols - 1, r), grid_node(level + 1, 0, r), true);
    }
  }
  // The portal drive, westwards from a node of level 0's west column.
  mine.portal = add_node(nodes[static_cast<std::size_t>(portal_base)].floor_position -
                             Vec3(m.portal_length_m, 0.0, 0.0),
                         0);
  degree.push_back(1);
  const int portal_edge = static_cast<int>(edges.size());
  add_edge(mine.portal, portal_base, false);

  // Dead-end drives into the free outward slots; the first one makes a 4-way
  // junction if the grid has none.
  struct Slot {
    int node;
    double angle;
  };
  std::vector<Slot> slots;
  for (int level = 0; level < levels; ++level) {
    for (int c = 0; c < cols; ++c) {
      slots.push_back({grid_node(level, c, 0), -0.5 * std::numbers::pi});
      slots.push_back({grid_node(level, c, rows - 1), 0.5 * std::numbers::pi});
    }
  }
  for (int r = 0; r < rows; ++r) {
    if (r != portal_row) slots.push_back({grid_node(0, 0, r), std::numbers::pi});
    slots.push_back({grid_node(levels - 1, cols - 1, r), 0.0});
  }
  for (int d = 0; d < m.dead_end_count; ++d) {
    const bool has_four_way =
        std::any_of(degree.begin(), degree.end(), [](int n) { return n >= 4; });
    std::vector<std::size_t> candidates;
    for (std::size_t s = 0; s < slots.size(); ++s) {
      if (has_four_way || degree[static_cast<std::size_t>(slots[s].node)] == 3) {
        candidates.push_back(s);
      }
    }
    if (candidates.empty()) {
      for (std::size_t s = 0; s < slots.size(); ++s) candidates.push_back(s);
    }
    const std::size_t pick = candidates[static_cast<std::size_t>(
        uniform_int(rng, 0, static_cast<std::int64_t>(candidates.size()) - 1))];
    const Slot slot = slots[pick];
    slots.erase(slots.begin() + static_cast<std::ptrdiff_t>(pick));
    const double angle = slot.angle + uniform(rng, -kSpurJitterRad, kSpurJitterRad);
    const double length = uniform(rng, m.min_dead_end_length_m, m.max_dead_end_length_m);
    const Vec3 base =
        nodes[static_cast<std::size_t>(slot.node)].floor_position;  // a copy: add_node grows nodes
    const int end = add_node(base + length * Vec3(std::cos(angle), std::sin(angle), 0.0),
                             nodes[static_cast<std::size_t>(slot.node)].level);
    degree.push_back(0);
    add_edge(slot.node, end, false);
    ++degree[static_cast<std::size_t>(slot.node)];
    ++degree[static_cast<std::size_t>(end)];
  }

  {
    std::vector<int> counted(nodes.size(), 0);
    for (const Edge& e : edges) {
      ++counted[static_cast<std::size_t>(e.a)];
      ++counted[static_cast<std::size_t>(e.b)];
    }
    if (counted != degree) throw std::logic_error("make_mine: node degrees out of step");
  }

  // Node chambers: as wide as their widest tunnel plus a margin (a dead end's
  // cap exactly as wide as its tunnel), as high as their highest.
  std::vector<Shape> node_shape(nodes.size());
  for (Shape& s : node_shape) s.height = 0.0;
  std::vector<double> widest(nodes.size(), 0.0);
  for (std::size_t n = 0; n < nodes.size(); ++n) nodes[n].degree = degree[n];
  for (const Edge& e : edges) {
    for (const int n : {e.a, e.b}) {
      const auto i = static_cast<std::size_t>(n);
      Shape& s = node_shape[i];
      if (e.width > widest[i]) {
        widest[i] = e.width;
        s.arched = e.shape.arched;
      }
      s.height = std::max(s.height, e.shape.height);
    }
  }
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    const double radius =
        nodes[n].degree >= 2 ? 0.5 * widest[n] + kChamberMarginM : 0.5 * widest[n];
    node_shape[n] = make_shape(2.0 * radius, node_shape[n].height, node_shape[n].arched);
    nodes[n].radius_m = radius;
  }

  // The solids and the grid around them.
  const double pad = m.wall_roughness_m + 3.0 * m.cell_size_m;
  std::vector<Solid> solids;
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    Solid s;
    s.node = true;
    s.a = nodes[n].floor_position;
    s.shape = node_shape[n];
    const double r = s.shape.half_w + pad;
    s.box_min = s.a - Vec3(r, r, pad);
    s.box_max = s.a + Vec3(r, r, s.shape.height + pad);
    solids.push_back(s);
  }
  for (const Edge& e : edges) {
    Solid s;
    s.a = nodes[static_cast<std::size_t>(e.a)].floor_position;
    s.b = nodes[static_cast<std::size_t>(e.b)].floor_position;
    s.length = std::hypot(s.b.x() - s.a.x(), s.b.y() - s.a.y());
    s.dir_x = (s.b.x() - s.a.x()) / s.length;
    s.dir_y = (s.b.y() - s.a.y()) / s.length;
    if (e.ramp) {
      s.flat_a = nodes[static_cast<std::size_t>(e.a)].radius_m;
      s.flat_b = nodes[static_cast<std::size_t>(e.b)].radius_m;
    }
    s.shape = e.shape;
    const double r = s.shape.half_w + pad;
    s.box_min = s.a.cwiseMin(s.b) - Vec3(r, r, pad);
    s.box_max = s.a.cwiseMax(s.b) + Vec3(r, r, s.shape.height + pad);
    solids.push_back(s);
  }
  Vec3 lo = solids.front().box_min;
  Vec3 hi = solids.front().box_max;
  for (const Solid& s : solids) {
    lo = lo.cwiseMin(s.box_min);
    hi = hi.cwiseMax(s.box_max);
  }
  Grid g;
  g.cell = m.cell_size_m;
  g.origin = lo - Vec3::Constant(2.0 * g.cell);
  const Vec3 n = ((hi - g.origin) / g.cell).array().ceil() + 3.0;
  g.nx = static_cast<std::size_t>(n.x());
  g.ny = static_cast<std::size_t>(n.y());
  g.nz = static_cast<std::size_t>(n.z());
  g.f.assign(g.nx * g.ny * g.nz, 1.0f);

  const std::uint64_t noise_seed = rng();
  const double band = m.wall_roughness_m + 2.0 * g.cell;
  for (const Solid& s : solids) {
    auto index_range = [&](double a, double b, double o, std::size_t count) {
      const auto i0 = static_cast<std::ptrdiff_t>(std::floor((a - o) / g.cell));
      const auto i1 = static_cast<std::ptrdiff_t>(std::ceil((b - o) / g.cell));
      return std::array<std::size_t, 2>{static_cast<std::size_t>(std::max<std::ptrdiff_t>(i0, 0)),
                                        static_cast<std::size_t>(std::min<std::ptrdiff_t>(
                                            i1, static_cast<std::ptrdiff_t>(count) - 1))};
    };
    const auto rx = index_range(s.box_min.x(), s.box_max.x(), g.origin.x(), g.nx);
    const auto ry = index_range(s.box_min.y(), s.box_max.y(), g.origin.y(), g.ny);
    const auto rz = index_range(s.box_min.z(), s.box_max.z(), g.origin.z(), g.nz);
    for (std::size_t k = rz[0]; k <= rz[1]; ++k) {
      for (std::size_t j = ry[0]; j <= ry[1]; ++j) {
        for (std::size_t i = rx[0]; i <= rx[1]; ++i) {
          const Vec3 p = g.point(i, j, k);
          double v = 0.0;
          double d = solid_sdf(s, p, v);
          if (m.wall_roughness_m > 0.0 && std::abs(d) < band && v > kRoughFloorClearM) {
            double w = std::min(1.0, (v - kRoughFloorClearM) / (kRoughFullM - kRoughFloorClearM));
            w = w * w * (3.0 - 2.0 * w);
            d += m.wall_roughness_m * w * roughness(p, m.roughness_wavelength_m, noise_seed);
          }
          float& cell = g.f[g.at(i, j, k)];
          cell = std::min(cell, static_cast<float>(d));
        }
      }
    }
  }
  for (float& v : g.f) {
    if (v == 0.0f) v = 1e-6f;  // a sample exactly on the surface counts as rock, just
  }
  // Terminates (each flip removes a rock sample); in practice one or two
  // passes of a handful of flips.
  while (resolve_saddles(g) > 0) {
  }

  World& w = mine.world;
  w.name = "mine";
  w.mesh = surface_nets(g);
  w.bounds.min = w.mesh.vertices.front();
  w.bounds.max = w.mesh.vertices.front();
  for (const Vec3& p : w.mesh.vertices) {
    w.bounds.min = w.bounds.min.cwiseMin(p);
    w.bounds.max = w.bounds.max.cwiseMax(p);
  }

  // The graph as published, with centrelines.
  for (std::size_t e = 0; e < edges.size(); ++e) {
    const Edge& edge = edges[e];
    MineTunnel t;
    t.from = edge.a;
    t.to = edge.b;
    t.width_m = edge.width;
    t.height_m = edge.shape.height;
    t.profile = edge.shape.arched ? TunnelProfile::kArched : TunnelProfile::kRectangular;
    t.ramp = edge.ramp;
    const MineNode& a = nodes[static_cast<std::size_t>(edge.a)];
    const MineNode& b = nodes[static_cast<std::size_t>(edge.b)];
    t.centreline.push_back(a.floor_position);
    if (edge.ramp) {
      Vec3 dir = b.floor_position - a.floor_position;
      dir.z() = 0.0;
      dir.normalize();
      t.centreline.push_back(a.floor_position + a.radius_m * dir);
      t.centreline.push_back(b.floor_position - b.radius_m * dir);
    }
    t.centreline.push_back(b.floor_position);
    for (std::size_t i = 1; i < t.centreline.size(); ++i) {
      t.length_m += (t.centreline[i] - t.centreline[i - 1]).norm();
    }
    mine.total_length_m += t.length_m;
    mine.tunnels.push_back(t);
  }

  // Landmarks.
  for (int level = 0; level < levels; ++level) {
    w.landmarks.push_back(Landmark{
        "floor", nodes[static_cast<std::size_t>(grid_node(level, 0, 0))].floor_position, level, 0});
  }
  std::vector<int> junctions_on(static_cast<std::size_t>(levels), 0);
  std::vector<int> dead_ends_on(static_cast<std::size_t>(levels), 0);
  const Vec3 up(0.0, 0.0, kLandmarkHeightM);
  for (const MineNode& node : nodes) {
    const auto level = static_cast<std::size_t>(node.level);
    if (node.degree >= 3) {
      w.landmarks.push_back(
          Landmark{"junction", node.floor_position + up, node.level, junctions_on[level]++});
    } else if (node.degree == 1) {
      w.landmarks.push_back(
          Landmark{"dead_end", node.floor_position + up, node.level, dead_ends_on[level]++});
    }
  }
  w.landmarks.push_back(
      Landmark{"portal", nodes[static_cast<std::size_t>(mine.portal)].floor_position + up, 0, 0});
  std::vector<int> ramps_from(static_cast<std::size_t>(levels), 0);
  for (const int e : ramp_edges) {
    const MineTunnel& t = mine.tunnels[static_cast<std::size_t>(e)];
    const int level = nodes[static_cast<std::size_t>(t.from)].level;
    const int index = ramps_from[static_cast<std::size_t>(level)]++;
    // Half a metre onto the flat at each end: the meshing rounds the kinks
    // where the slope begins and ends over about a cell.
    const Vec3 along =
        (t.centreline[2] - t.centreline[1]).cwiseProduct(Vec3(1.0, 1.0, 0.0)).normalized();
    w.landmarks.push_back(
        Landmark{"ramp_top", t.centreline[1] - kRampLandmarkSetbackM * along, level, index});
    w.landmarks.push_back(
        Landmark{"ramp_bottom", t.centreline[2] + kRampLandmarkSetbackM * along, level, index});
  }

  // Starts along the portal drive, facing into the mine.
  const MineTunnel& drive = mine.tunnels[static_cast<std::size_t>(portal_edge)];
  const MineNode& portal = nodes[static_cast<std::size_t>(mine.portal)];
  Vec3 inward = nodes[static_cast<std::size_t>(portal_base)].floor_position - portal.floor_position;
  inward.normalize();
  const double yaw = std::atan2(inward.y(), inward.x());
  const Vec3 side = Vec3::UnitZ().cross(inward);
  for (int i = 0; i < 5; ++i) {
    w.ugv_starts.push_back(
        Pose{portal.floor_position + (portal.radius_m + 1.0 + kStartSpacingM * i) * inward, yaw});
  }
  for (int i = 0; i < 2; ++i) {
    const double lateral = std::min(1.0, 0.5 * drive.width_m - 0.6);
    w.uav_starts.push_back(Pose{portal.floor_position +
                                    (portal.radius_m + 1.75 + 3.0 * kStartSpacingM * i) * inward +
                                    lateral * side + up,
                                yaw});
  }
  return mine;
}

World make_mine(const MineOptions& options, std::uint64_t seed) {
  return make_mine_with_graph(options, seed).world;
}

}  // namespace sightline::sim
