#pragma once

// The dense baseline the paper leaves open: frontiers from an OctoMap instead
// of from point-cloud visibility. Scans are inserted with insertPointCloud
// (ray casting every point through the grid); a frontier voxel is a free
// voxel with an unknown 6-neighbour; frontier voxels are grouped by region
// growing over their 26-neighbourhood with the same diameter limit eta_dia as
// Algorithm 1, groups smaller than eta_area are dropped, and each group is
// summarised as a Gaussian with an area, like a visibility frontier, so that
// the same observer, discount and selection code runs on either.
//
// Incremental: an update re-examines the voxels within range of the sensor
// (where insertion can have changed anything), dissolves and regrows only the
// groups that touch that region, and keeps every other group and its uid.
// A regrown group takes the uid of the old group it shares most voxels with.
//
// OctoMap's headers stay in the .cpp (pimpl).

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::agent {

struct OctomapFrontierOptions {
  /// Voxel edge, metres (the 0.3 m). Range [0.05, 2].
  double resolution_m = 0.3;
  /// insertPointCloud's maximum range and the extraction radius, metres (the
  /// paper's d_max = 9 m). Range (0, 200].
  double max_range_m = 9.0;
  /// Extra radius re-examined beyond max_range_m, metres: scans inserted
  /// between two updates changed voxels around their own origins. Range [0, 50].
  double refresh_margin_m = 2.0;
  /// eta_dia, metres: a voxel joins a group only within half this of the
  /// group's seed (as Algorithm 1). Range (0, 100].
  double max_diameter_m = 4.5;
  /// eta_area, square metres: groups whose voxel-face area (count x
  /// resolution^2) is at most this are dropped. Range [0, 1e6].
  double min_area_m2 = 0.2;
  /// The region worth exploring, as core::FrontierPipelineOptions::
  /// frontier_region: free voxels whose centres lie outside it are never
  /// frontier voxels. Unset: everywhere. Corners finite, min < max.
  std::optional<std::pair<core::Vec3, core::Vec3>> region;
  /// Group uids start at id_base + 1 (core::TrackerOptions::id_base).
  /// Range [0, 2^62].
  std::uint64_t id_base = 0;
};

core::Status validate(const OctomapFrontierOptions& options);

struct OctomapFrontier {
  std::uint64_t uid = 0;
  /// Increases whenever the group's voxels change.
  std::uint32_t version = 0;
  core::Gaussian3 gaussian;
  double area_m2 = 0.0;
  /// Centres of the group's frontier voxels.
  std::vector<core::Vec3> voxels;
  double updated_s = 0.0;
};

struct OctomapUpdateReport {
  std::vector<std::uint64_t> added;
  std::vector<std::uint64_t> updated;
  std::vector<std::uint64_t> removed;
  /// Frontier voxels found within the refreshed radius.
  std::size_t voxels_in_range = 0;
};

class OctomapFrontierMap {
 public:
  /// Throws std::invalid_argument on options that fail validate().
  explicit OctomapFrontierMap(const OctomapFrontierOptions& options = {});
  ~OctomapFrontierMap();
  OctomapFrontierMap(OctomapFrontierMap&&) noexcept;
  OctomapFrontierMap& operator=(OctomapFrontierMap&&) noexcept;

  const OctomapFrontierOptions& options() const;

  /// insertPointCloud of one scan from `origin` with the maximum range.
  /// Non-finite points are skipped.
  void insert(std::span<const core::Vec3f> points, const core::Vec3& origin);

  /// The frontier voxels within `radius_m` of `center` as they are now
  /// (centres; appended to `out` when given). Returns their count.
  std::size_t extract(const core::Vec3& center, double radius_m,
                      std::vector<core::Vec3>* out = nullptr) const;

  /// Refreshes the frontier voxels around `center` and regrows the groups
  /// there; `time_s` stamps the groups it changes.
  OctomapUpdateReport update(const core::Vec3& center, double time_s);

  std::vector<OctomapFrontier> frontiers() const;
  std::optional<OctomapFrontier> frontier(std::uint64_t uid) const;
  std::size_t frontier_count() const;
  std::size_t frontier_voxel_count() const;
  /// Leaf and inner nodes of the octree (its memory grows with this).
  std::size_t tree_nodes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sightline::agent
