#pragma once

// The visible mesh of one viewpoint with its frontier points: the paper's
// (V, T, F) after eq. 6, and the discontinuity splitting of eq. 7-8.

#include <cstdint>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/point_set.h"
#include "sightline/core/result.h"
#include "sightline/core/surface_index.h"
#include "sightline/core/visibility.h"

namespace sightline::core {

/// V, T and F of one viewpoint. Vertex attributes are parallel arrays.
struct FrontierMesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;  ///< facing the viewpoint
  std::vector<PointKind> kinds;
  std::vector<std::uint8_t> is_frontier;  ///< 1 when the vertex is in F
  /// Index into P of the point each vertex is; -1 for split midpoints.
  std::vector<std::int32_t> source;
  /// Surface normal carried from P; zero for sphere points and midpoints.
  std::vector<Vec3f> normals;

  std::size_t vertex_count() const { return vertices.size(); }
  std::size_t frontier_point_count() const;
};

/// V = the visible points of P, T = the visible mesh, F = the visible sphere
/// points (eq. 6). Vertices keep the order of P.
FrontierMesh make_frontier_mesh(const PointSet& points, const VisibilityResult& visibility);

struct DiscontinuityOptions {
  /// Edges longer than this are depth discontinuities, metres (eta_disc).
  /// Range [0.05, 100].
  double long_edge_m = 0.8;
  /// Rounds of splitting. The paper splits once (1); more rounds split the new
  /// edges that are still long, a finer splitting the paper suggests for small
  /// openings. Range [1, 8].
  int max_levels = 1;
  /// Beyond the paper: a long edge whose midpoint lies within this distance of
  /// an observed surface point (a voxel mean within d_max) runs along a surface
  /// rather than across free space, and is not split. The hull triangulates
  /// floors and walls seen at grazing angles with edges longer than eta_disc
  /// (stretched by range / height), which the pure criterion turns into
  /// spurious frontiers along every corridor; the midpoint of a long edge
  /// across a concave corner lies about 0.35 L from both surfaces. The default
  /// 1.5 d_vox removes both kinds on the test corridor and keeps a side door's
  /// frontier (docs/architecture.md, "Discontinuity frontiers"). Metres;
  /// 0 disables the check and reproduces the paper. Range [0, 5].
  double surface_check_radius_m = 0.45;
};

Status validate(const DiscontinuityOptions& options);

struct DiscontinuityCounts {
  std::size_t long_edges = 0;  ///< edges split (each shared edge once)
  std::size_t on_surface = 0;  ///< long edges kept because they lie on a surface
  std::size_t triangles_one_long = 0;
  std::size_t triangles_two_long = 0;
  std::size_t triangles_three_long = 0;
  /// Frontier points outside FrontierPipelineOptions::frontier_region, unmarked.
  std::size_t outside_region = 0;
};

/// Splits every edge longer than long_edge_m at its midpoint, adds the
/// midpoint to V and F, and replaces each affected triangle by 2, 3 or 4
/// triangles (one, two or three long edges), eq. 7-8. A midpoint is shared by
/// the triangles on both sides of its edge, so the mesh stays watertight, and
/// orientation is kept.
/// `surfaces` holds the observed surface points for the surface check; null
/// (or a radius of 0) splits every long edge, as the paper does.
DiscontinuityCounts split_long_edges(FrontierMesh& mesh, const DiscontinuityOptions& options,
                                     const SurfaceIndex* surfaces = nullptr);

}  // namespace sightline::core
