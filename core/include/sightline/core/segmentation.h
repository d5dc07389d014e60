#pragma once

// Frontier segmentation (paper III-A.4, Algorithm 1): region growing over the
// frontier triangles (those with a frontier vertex), limited in extent by
// eta_dia, groups with area below eta_area discarded.

#include <cstdint>
#include <vector>

#include "sightline/core/frontier_mesh.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::core {

/// One frontier: a connected patch of frontier triangles.
struct Frontier {
  std::uint64_t uid = 0;
  std::vector<Vec3> vertices;                 ///< V_f
  std::vector<Triangle> triangles;            ///< T_f, indices into `vertices`
  std::vector<std::int32_t> frontier_points;  ///< F_f, indices into `vertices`
  /// Where V_f and T_f sit in the viewpoint's FrontierMesh.
  std::vector<std::int32_t> mesh_vertices;
  std::vector<std::int32_t> mesh_triangles;
  double area_m2 = 0.0;  ///< Area(T_f)
  Gaussian3 gaussian;    ///< mean and covariance of V_f
};

struct SegmentationOptions {
  /// eta_dia, metres: a triangle joins a frontier only when its centroid lies
  /// within this distance of the centroid of the frontier's anchor triangle
  /// (Algorithm 1), so a frontier spans at most twice this. The paper gives no
  /// value; the default is d_max / 2, so a sensor at a frontier's anchor has
  /// every triangle of it in range, and one frontier covers a doorway or a
  /// corridor end seen from a few metres (docs/architecture.md). Range [0.1, 1000].
  double diameter_limit_m = 4.5;
  /// eta_area, square metres: frontiers with Area(T_f) <= this are discarded.
  /// Range [0, 1e6].
  double min_area_m2 = 0.2;
  /// Algorithm 1 grows over triangles sharing at least one vertex
  /// (|X n R| >= 1); the paper's text says "share an edge". True follows the
  /// algorithm, false the text.
  bool grow_through_shared_vertex = true;
};

Status validate(const SegmentationOptions& options);

struct SegmentationCounts {
  std::size_t frontier_triangles = 0;  ///< |U| at the start
  std::size_t groups = 0;              ///< regions grown
  std::size_t discarded_small = 0;     ///< groups failing the area filter
};

/// Algorithm 1 over `mesh`. Anchors are taken in triangle order, so the result
/// is deterministic. Frontiers get uids first_uid, first_uid + 1, ...
std::vector<Frontier> segment_frontiers(const FrontierMesh& mesh,
                                        const SegmentationOptions& options,
                                        std::uint64_t first_uid = 1,
                                        SegmentationCounts* counts = nullptr);

}  // namespace sightline::core
