#include "sightline/core/star_mesh_index.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sightline::core {

namespace {

constexpr int kFaces = 6;
constexpr int kCellsPerFace = StarMeshIndex::kCells * StarMeshIndex::kCells;

// Face of direction d: 2 * axis + (negative ? 1 : 0), with the two in-face
// coordinates (gnomonic projection onto the face plane).
struct FaceCoords {
  int face;
  double u, v;
};

FaceCoords face_coords(const Vec3& d) {
  const Vec3 a = d.cwiseAbs();
  int axis = 0;
  if (a.y() > a[axis]) axis = 1;
  if (a.z() > a[axis]) axis = 2;
  const double major = a[axis];
  return {2 * axis + (d[axis] < 0 ? 1 : 0), d[(axis + 1) % 3] / major, d[(axis + 2) % 3] / major};
}

int to_cell(double t) {
  return std::clamp(static_cast<int>((t + 1.0) * 0.5 * StarMeshIndex::kCells), 0,
                    StarMeshIndex::kCells - 1);
}

// Moller-Trumbore from the origin (0, 0, 0) along d; returns t (d's units).
std::optional<double> intersect(const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e1 = b - a, e2 = c - a;
  const Vec3 p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-18) return std::nullopt;
  const double inv = 1.0 / det;
  const Vec3 s = -a;
  const double u = s.dot(p) * inv;
  constexpr double eps = 1e-9;  // edges shared by two triangles: count on both
  if (u < -eps || u > 1.0 + eps) return std::nullopt;
  const Vec3 q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < -eps || u + v > 1.0 + eps) return std::nullopt;
  const double t = e2.dot(q) * inv;
  if (t <= 0.0) return std::nullopt;
  return t;
}

}  // namespace

int StarMeshIndex::cell_of(const Vec3& d) {
  const FaceCoords f = face_coords(d);
  return f.face * kCellsPerFace + to_cell(f.u) * kCells + to_cell(f.v);
}

StarMeshIndex::StarMeshIndex(const Vec3& origin, std::vector<Vec3f> vertices,
                             const std::vector<Triangle>& triangles)
    : origin_(origin), vertices_(std::move(vertices)) {
  for (Vec3f& v : vertices_) v -= origin.cast<float>();
  // Cells each triangle may cover: per cube face, the box of its vertices'
  // gnomonic projections (exact for the footprint, which projects to the
  // triangle of the projected vertices); a triangle reaching behind a face's
  // plane takes that whole face.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> entries;  // (cell, triangle)
  entries.reserve(triangles.size() * 2);
  for (const Triangle& t : triangles) {
    const Vec3 p[3] = {vertices_[t[0]].cast<double>(), vertices_[t[1]].cast<double>(),
                       vertices_[t[2]].cast<double>()};
    const double area2 = (p[1] - p[0]).cross(p[2] - p[0]).norm();
    if (!(area2 > 1e-12) || p[0].squaredNorm() < 1e-18 || p[1].squaredNorm() < 1e-18 ||
        p[2].squaredNorm() < 1e-18) {
      continue;
    }
    const auto index = static_cast<std::uint32_t>(tris_.size());
    tris_.push_back(t);
    // A triangle whose three vertices lie strictly inside one face's frustum
    // lies inside it (the frustum is a convex cone) and clips to nothing on
    // the other faces: there, some plane has all three strictly outside (the
    // signs of these differences are exact in floating point). Most do.
    int only_face = -1;
    {
      const Vec3 a = p[0].cwiseAbs();
      int axis = 0;
      if (a.y() > a[axis]) axis = 1;
      if (a.z() > a[axis]) axis = 2;
      const double sign = p[0][axis] < 0.0 ? -1.0 : 1.0;
      const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
      bool inside = true;
      for (int k = 0; k < 3 && inside; ++k) {
        const Vec3& q = p[k];
        inside = sign * q[axis] - q[ua] > 0.0 && sign * q[axis] + q[ua] > 0.0 &&
                 sign * q[axis] - q[va] > 0.0 && sign * q[axis] + q[va] > 0.0;
      }
      if (inside) only_face = 2 * axis + (sign < 0.0 ? 1 : 0);
    }
    for (int face = 0; face < kFaces; ++face) {
      if (only_face >= 0 && face != only_face) continue;
      const int axis = face / 2;
      const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
      const double sign = face % 2 == 0 ? 1.0 : -1.0;
      // Clip the triangle to the face's frustum (|q_u|, |q_v| <= major), then
      // bound the gnomonic projection of the clipped polygon: exact, where
      // taking the whole face for a triangle crossing the face plane made
      // the index hundreds of times larger.
      Vec3 poly[16];
      Vec3 next_poly[16];
      int n = 3;
      for (int k = 0; k < 3; ++k) poly[k] = p[k];
      for (int plane = 0; plane < 4 && n > 0; ++plane) {
        const int c = plane < 2 ? ua : va;
        const double cs = plane % 2 == 0 ? 1.0 : -1.0;
        auto f = [&](const Vec3& q) { return sign * q[axis] - cs * q[c]; };
        int m = 0;
        for (int k = 0; k < n; ++k) {
          const Vec3& a = poly[k];
          const Vec3& b = poly[(k + 1) % n];
          const double fa = f(a), fb = f(b);
          if (fa >= 0.0) next_poly[m++] = a;
          if ((fa >= 0.0) != (fb >= 0.0)) next_poly[m++] = a + (fa / (fa - fb)) * (b - a);
        }
        n = m;
        for (int k = 0; k < n; ++k) poly[k] = next_poly[k];
      }
      if (n < 3) continue;
      double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
      bool degenerate = false;
      for (int k = 0; k < n; ++k) {
        const double major = sign * poly[k][axis];
        if (!(major > 1e-12 * poly[k].norm()) || !(major > 0.0)) {
          degenerate = true;
          break;
        }
        const double u = poly[k][ua] / major, v = poly[k][va] / major;
        umin = std::min(umin, u), umax = std::max(umax, u);
        vmin = std::min(vmin, v), vmax = std::max(vmax, v);
      }
      int u0 = 0, u1 = kCells - 1, v0 = 0, v1 = kCells - 1;
      if (!degenerate) {
        constexpr double pad = 1e-9;
        u0 = to_cell(umin - pad), u1 = to_cell(umax + pad);
        v0 = to_cell(vmin - pad), v1 = to_cell(vmax + pad);
      }
      for (int u = u0; u <= u1; ++u) {
        for (int v = v0; v <= v1; ++v) {
          entries.emplace_back(static_cast<std::uint32_t>(face * kCellsPerFace + u * kCells + v),
                               index);
        }
      }
    }
  }
  // Per cell, its triangles in index order (a counting sort: the entries
  // come in triangle order, and a triangle lists a cell at most once).
  cell_start_.assign(kFaces * kCellsPerFace + 1, 0);
  for (const auto& e : entries) ++cell_start_[e.first + 1];
  for (std::size_t i = 1; i < cell_start_.size(); ++i) cell_start_[i] += cell_start_[i - 1];
  cell_tris_.resize(entries.size());
  std::vector<std::uint32_t> next(cell_start_.begin(), cell_start_.end() - 1);
  for (const auto& e : entries) cell_tris_[next[e.first]++] = e.second;
}

std::optional<double> StarMeshIndex::first_hit(const Vec3& target) const {
  const Vec3 d = target - origin_;
  const double len = d.norm();
  if (!(len > 0.0) || !std::isfinite(len) || cell_start_.empty()) return std::nullopt;
  const Vec3 dir = d / len;
  const int cell = cell_of(dir);
  std::optional<double> best;
  for (std::uint32_t k = cell_start_[cell]; k < cell_start_[cell + 1]; ++k) {
    const Triangle& t = tris_[cell_tris_[k]];
    const auto hit = intersect(dir, vertices_[t[0]].cast<double>(), vertices_[t[1]].cast<double>(),
                               vertices_[t[2]].cast<double>());
    if (hit && (!best || *hit < *best)) best = hit;
  }
  return best;
}

bool StarMeshIndex::observes(const Vec3& p, double margin_m, double max_range_m) const {
  const double r = (p - origin_).norm();
  if (!(r <= max_range_m)) return false;
  const auto hit = first_hit(p);
  return hit.has_value() && *hit >= r + margin_m;
}

std::size_t StarMeshIndex::memory_bytes() const {
  return vertices_.size() * sizeof(Vec3f) + tris_.size() * sizeof(Triangle) +
         cell_start_.size() * sizeof(std::uint32_t) + cell_tris_.size() * sizeof(std::uint32_t);
}

}  // namespace sightline::core
