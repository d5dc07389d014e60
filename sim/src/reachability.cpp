#include "sightline/sim/reachability.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "sightline/sim/vehicle.h"

namespace sightline::sim {

namespace {

constexpr double kShrinkM = 1e-6;             // see reachability.h: touching is not intersecting
constexpr double kMaxVoxels = 134217728.0;    // 2^27
constexpr double kMaxFineCells = 67108864.0;  // 2^26, one byte each

core::Error bad_argument(const std::string& message) {
  return core::make_error(core::ErrorCode::kInvalidArgument, message);
}

// Separating-axis test of triangle (a, b, c) against the box centred at the
// origin with half extents h (Akenine-Moeller, "Fast 3D triangle-box overlap
// testing", 2001). The triangle is given relative to the box centre.
bool triangle_box_overlap(const core::Vec3& a, const core::Vec3& b, const core::Vec3& c,
                          const core::Vec3& h) {
  const std::array<core::Vec3, 3> v{a, b, c};
  const std::array<core::Vec3, 3> e{b - a, c - b, a - c};
  // Nine axes: box axis x triangle edge.
  for (int k = 0; k < 3; ++k) {
    const core::Vec3 unit = core::Vec3::Unit(k);
    for (const core::Vec3& edge : e) {
      const core::Vec3 axis = unit.cross(edge);
      const double p0 = axis.dot(v[0]);
      const double p1 = axis.dot(v[1]);
      const double p2 = axis.dot(v[2]);
      const double r = h.cwiseProduct(axis.cwiseAbs()).sum();
      if (std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r) return false;
    }
  }
  // Three box axes.
  for (int k = 0; k < 3; ++k) {
    if (std::min({a[k], b[k], c[k]}) > h[k] || std::max({a[k], b[k], c[k]}) < -h[k]) {
      return false;
    }
  }
  // The triangle's plane.
  const core::Vec3 n = e[0].cross(e[1]);
  const double d = n.dot(a);
  const double r = h.cwiseProduct(n.cwiseAbs()).sum();
  return std::abs(d) <= r;
}

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision
// Detection, 5.1.5).
core::Vec3 closest_on_triangle(const core::Vec3& p, const core::Vec3& a, const core::Vec3& b,
                               const core::Vec3& c) {
  const core::Vec3 ab = b - a;
  const core::Vec3 ac = c - a;
  const core::Vec3 ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const core::Vec3 bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const core::Vec3 cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// Voxel index range [lo, hi] (clamped to the grid) of cells whose extent,
// grown by `margin`, meets [min_p, max_p].
void cell_range(const VoxelMask& m, const core::Vec3& min_p, const core::Vec3& max_p, double margin,
                Cell& lo, Cell& hi) {
  for (int k = 0; k < 3; ++k) {
    const double c = m.cell_size();
    const double o = m.bounds().min[k];
    lo[k] = std::max(0, static_cast<int>(std::floor((min_p[k] - margin - o) / c)));
    hi[k] = std::min(m.dims()[k] - 1, static_cast<int>(std::floor((max_p[k] + margin - o) / c)));
  }
}

// A grid of points (cell centres) for the UAV's centre, finer than the voxels.
struct FineGrid {
  FineGrid(const Bounds& b, double cell) : origin(b.min), size(cell) {
    dims = (b.size() / cell).array().ceil().cast<int>().max(1);
  }
  bool contains(const Cell& c) const {
    return (c.array() >= 0).all() && (c.array() < dims.array()).all();
  }
  std::size_t count() const {
    return static_cast<std::size_t>(dims.x()) * static_cast<std::size_t>(dims.y()) *
           static_cast<std::size_t>(dims.z());
  }
  std::size_t index(const Cell& c) const {
    return (static_cast<std::size_t>(c.z()) * static_cast<std::size_t>(dims.y()) +
            static_cast<std::size_t>(c.y())) *
               static_cast<std::size_t>(dims.x()) +
           static_cast<std::size_t>(c.x());
  }
  core::Vec3 centre(const Cell& c) const {
    return origin + (c.cast<double>().array() + 0.5).matrix() * size;
  }
  Cell cell_of(const core::Vec3& p) const {
    return ((p - origin) / size).array().floor().cast<int>();
  }
  // Index range of the cells whose centre lies within `margin` of [lo_p, hi_p]'s box.
  void centres_within(const core::Vec3& lo_p, const core::Vec3& hi_p, double margin, Cell& lo,
                      Cell& hi) const {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max(0, static_cast<int>(std::ceil((lo_p[k] - margin - origin[k]) / size - 0.5)));
      hi[k] = std::min(dims[k] - 1,
                       static_cast<int>(std::floor((hi_p[k] + margin - origin[k]) / size - 0.5)));
    }
  }

  core::Vec3 origin;
  double size;
  Cell dims;
};

const std::array<Cell, 6> kFaceNeighbours{Cell(1, 0, 0),  Cell(-1, 0, 0), Cell(0, 1, 0),
                                          Cell(0, -1, 0), Cell(0, 0, 1),  Cell(0, 0, -1)};

}  // namespace

core::Result<Reachability> analyse_reachability(const World& world, const RayCaster& caster,
                                                const UgvLimits& ugv, const UavLimits& uav,
                                                double cell_m) {
  if (const core::Status s = validate(ugv); !s.ok()) return s.error();
  core::Result<WalkableSurface> surface = WalkableSurface::build(caster, world.bounds, ugv, 0.1);
  if (!surface.ok()) return surface.error();
  return analyse_reachability(world, caster, *surface, uav, cell_m);
}

core::Result<Reachability> analyse_reachability(const World& world, const RayCaster& caster,
                                                const WalkableSurface& surface,
                                                const UavLimits& uav, double cell_m) {
  if (const core::Status s = validate(uav); !s.ok()) return s.error();
  const Bounds& bounds = world.bounds;
  if (!bounds.min.allFinite() || !bounds.max.allFinite() ||
      !(bounds.max.array() > bounds.min.array()).all()) {
    return bad_argument("world bounds must be finite with min < max on every axis");
  }
  if (surface.bounds().min != bounds.min || surface.bounds().max != bounds.max) {
    return bad_argument("the walkable surface was built for other bounds than the world's");
  }
  if (!(cell_m >= 0.05 && cell_m <= 5.0)) {
    return bad_argument("cell_m must lie in [0.05, 5], got " + std::to_string(cell_m));
  }
  if ((bounds.size() / cell_m).array().ceil().prod() > kMaxVoxels) {
    return core::make_error(core::ErrorCode::kLimitExceeded,
                            "reachability: more than 2^27 voxels at this cell size");
  }
  const core::TriangleMesh& mesh = world.mesh;
  const auto vertex_count = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (const std::int32_t i : mesh.triangles[t]) {
      if (i < 0 || i >= vertex_count) {
        return bad_argument("triangle " + std::to_string(t) + " has vertex index " +
                            std::to_string(i) + " outside the vertex array");
      }
    }
  }
  for (const core::Vec3& v : mesh.vertices) {
    if (!v.allFinite())
      return core::make_error(core::ErrorCode::kNonFinite, "mesh vertex not finite");
  }

  Reachability r;
  r.free = VoxelMask(bounds, cell_m);
  r.ugv = VoxelMask(bounds, cell_m);
  r.uav = VoxelMask(bounds, cell_m);
  VoxelMask occupied(bounds, cell_m);
  const core::Vec3 half = core::Vec3::Constant(0.5 * cell_m - kShrinkM);
  for (const core::Triangle& t : mesh.triangles) {
    const core::Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const core::Vec3& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const core::Vec3& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    if ((b - a).cross(c - a).squaredNorm() == 0.0) continue;  // never hit by a ray either
    const core::Vec3 lo_p = a.cwiseMin(b).cwiseMin(c);
    const core::Vec3 hi_p = a.cwiseMax(b).cwiseMax(c);
    Cell lo;
    Cell hi;
    cell_range(occupied, lo_p, hi_p, 0.0, lo, hi);
    for (int z = lo.z(); z <= hi.z(); ++z) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int x = lo.x(); x <= hi.x(); ++x) {
          const Cell cell(x, y, z);
          if (occupied.get(cell)) continue;
          const core::Vec3 centre = occupied.center_of(cell);
          if (triangle_box_overlap(a - centre, b - centre, c - centre, half)) occupied.set(cell);
        }
      }
    }
  }
  for (std::size_t i = 0; i < r.free.cell_count(); ++i) r.free.set_index(i, !occupied.get_index(i));

  // UAV: where its centre can go, on a finer grid, then the free voxels its
  // sphere touches from there.
  // cell_m / 5 where it fits in 2^26 cells, else cell_m / 4 ... / 1 (large
  // worlds: the clearance is then resolved more coarsely, more conservatively
  // at narrow doors); always under 2 radius_m, so no wall can be jumped.
  const double radius = uav.radius_m;
  double fine_cell = 0.0;
  for (int k = 5; k >= 1; --k) {
    fine_cell = std::min(cell_m / k, 1.9 * radius);
    if ((bounds.size() / fine_cell).array().ceil().prod() <= kMaxFineCells) break;
  }
  if ((bounds.size() / fine_cell).array().ceil().prod() > kMaxFineCells) {
    return core::make_error(core::ErrorCode::kLimitExceeded,
                            "reachability: the UAV clearance grid would exceed 2^26 cells; use a "
                            "larger cell_m");
  }
  const FineGrid fine(bounds, fine_cell);
  constexpr std::uint8_t kNear = 1;     // centre within radius_m of a triangle
  constexpr std::uint8_t kReached = 2;  // the flood fill got here
  std::vector<std::uint8_t> flags(fine.count(), 0);
  for (const core::Triangle& t : mesh.triangles) {
    const core::Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const core::Vec3& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const core::Vec3& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    if ((b - a).cross(c - a).squaredNorm() == 0.0) continue;
    Cell lo;
    Cell hi;
    fine.centres_within(a.cwiseMin(b).cwiseMin(c), a.cwiseMax(b).cwiseMax(c), radius, lo, hi);
    for (int z = lo.z(); z <= hi.z(); ++z) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int x = lo.x(); x <= hi.x(); ++x) {
          const std::size_t i = fine.index(Cell(x, y, z));
          if ((flags[i] & kNear) != 0) continue;
          const core::Vec3 p = fine.centre(Cell(x, y, z));
          if ((closest_on_triangle(p, a, b, c) - p).squaredNorm() < radius * radius) {
            flags[i] |= kNear;
          }
        }
      }
    }
  }
  std::vector<Cell> queue;
  auto seed = [&](const Cell& c) {
    const std::size_t i = fine.index(c);
    if ((flags[i] & kReached) == 0) {
      flags[i] |= kReached;
      queue.push_back(c);
    }
  };
  for (std::size_t s = 0; s < world.uav_starts.size(); ++s) {
    const core::Vec3& p = world.uav_starts[s].position;
    const Cell home = fine.cell_of(p);
    bool seeded = false;
    if (p.allFinite()) {
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const Cell c = home + Cell(dx, dy, dz);
            if (!fine.contains(c) || (flags[fine.index(c)] & kNear) != 0) continue;
            if (c != home && caster.occluded(p, fine.centre(c))) continue;
            seed(c);
            seeded = true;
          }
        }
      }
    }
    if (!seeded) {
      return bad_argument("UAV start " + std::to_string(s) +
                          " lies within radius_m of geometry or outside the bounds");
    }
  }
  while (!queue.empty()) {
    const Cell c = queue.back();
    queue.pop_back();
    for (const Cell& d : kFaceNeighbours) {
      const Cell n = c + d;
      if (!fine.contains(n) || (flags[fine.index(n)] & (kNear | kReached)) != 0) continue;
      seed(n);
    }
  }
  const Cell fdims = fine.dims;
  const double half_cell = 0.5 * cell_m;
  for (int z = 0; z < fdims.z(); ++z) {
    for (int y = 0; y < fdims.y(); ++y) {
      for (int x = 0; x < fdims.x(); ++x) {
        if ((flags[fine.index(Cell(x, y, z))] & kReached) == 0) continue;
        const core::Vec3 p = fine.centre(Cell(x, y, z));
        Cell lo;
        Cell hi;
        cell_range(r.uav, p, p, radius, lo, hi);
        for (int vz = lo.z(); vz <= hi.z(); ++vz) {
          for (int vy = lo.y(); vy <= hi.y(); ++vy) {
            for (int vx = lo.x(); vx <= hi.x(); ++vx) {
              const Cell v(vx, vy, vz);
              if (r.uav.get(v) || !r.free.get(v)) continue;
              const core::Vec3 gap =
                  ((p - r.uav.center_of(v)).cwiseAbs().array() - half_cell).max(0.0).matrix();
              if (gap.squaredNorm() <= radius * radius) r.uav.set(v);
            }
          }
        }
      }
    }
  }

  // UGV: free voxels between the reachable ground and its ceiling.
  std::vector<char> reachable(surface.cells().size(), 0);
  for (std::size_t s = 0; s < world.ugv_starts.size(); ++s) {
    const std::vector<std::size_t> cells = surface.reachable_cells(world.ugv_starts[s].position);
    if (cells.empty()) {
      return bad_argument("UGV start " + std::to_string(s) + " has no traversable ground under it");
    }
    for (const std::size_t c : cells) reachable[c] = 1;
  }
  for (std::size_t n = 0; n < reachable.size(); ++n) {
    if (reachable[n] == 0) continue;
    const SurfaceCell& cell = surface.cells()[n];
    const Cell column = r.ugv.cell_of(cell.point);
    const double z0 = (cell.point.z() - bounds.min.z()) / cell_m - 0.5;
    const double z1 = (cell.point.z() + cell.headroom_m - bounds.min.z()) / cell_m - 0.5;
    const int k0 = std::max(0, static_cast<int>(std::ceil(z0)));
    const int k1 = std::min(r.ugv.dims().z() - 1, static_cast<int>(std::floor(z1)));
    for (int k = k0; k <= k1; ++k) {
      const Cell c(column.x(), column.y(), k);
      if (r.free.get(c)) r.ugv.set(c);
    }
  }

  std::size_t team = 0;
  for (std::size_t i = 0; i < r.free.cell_count(); ++i) {
    team += (r.ugv.get_index(i) || r.uav.get_index(i)) ? 1 : 0;
  }
  r.free_m3 = r.free.volume_m3();
  r.ugv_m3 = r.ugv.volume_m3();
  r.uav_m3 = r.uav.volume_m3();
  r.team_m3 = static_cast<double>(team) * r.free.cell_volume_m3();
  return r;
}

}  // namespace sightline::sim
