#pragma once

// Explored volume over time, the simulator's ground truth for exploration-rate
// figures (issue 3, "Ground truth"), measured two ways:
//
// (a) Observed free space. Each LiDAR ray is the segment from its origin to
//     its return, cut at sensor_range_m from the origin. It is walked through
//     the grid of the reachable mask (3-D DDA, Amanatides & Woo 1987), and
//     every cell it passes through is observed, with these rules:
//       - the cell holding the origin counts, and so does a cell the segment
//         only clips (any positive length inside it; where the segment passes
//         exactly through an edge or corner, only the cells the DDA steps
//         into count, one per axis crossing);
//       - the cell holding a return within range does not: it holds the
//         surface, not free space;
//       - a ray cut at sensor_range_m saw free space up to the cut, so the
//         cell holding the cut point counts;
//       - only cells of the reachable mask count; parts of a ray outside the
//         mask's grid are ignored (a ray from outside still counts inside).
//     observed_free_m3() = observed cells x cell volume, observed_fraction()
//     = observed cells / reachable cells.
// (b) The metric of the CMU exploration benchmark (Cao et al., 2021): 0.5 m
//     cells over the same bounds holding at least one LiDAR return, times
//     0.125 m^3. Only returns within sensor_range_m of their origin and inside
//     the bounds count (pass the LiDAR's max range to count every return).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/sim/lidar.h"
#include "sightline/sim/voxel_mask.h"

namespace sightline::sim {

/// Edge of the CMU benchmark's cells, metres (cell volume 0.125 m^3).
inline constexpr double kCmuCellM = 0.5;

/// One point of the explored-volume timeline.
struct GroundTruthSample {
  double time_s = 0.0;
  /// Metric (a): observed reachable free space, m^3.
  double observed_free_m3 = 0.0;
  /// Metric (a) as a fraction of the reachable volume, [0, 1].
  double fraction = 0.0;
  /// Metric (b): cells holding a return x 0.125, m^3.
  double cmu_m3 = 0.0;
  /// Distance travelled by all agents so far, metres.
  double distance_m = 0.0;
};

/// Accumulates both explored-volume metrics over the scans of every agent, and
/// each agent's distance travelled. add_scan(), add_rays() and add_ray() may run
/// concurrently on several threads (e.g. one per agent): cells are marked
/// atomically and each is counted once, by whichever ray marks it first, so
/// the counts do not depend on the order. Nothing else may overlap them.
class GroundTruth {
 public:
  static constexpr std::size_t kMaxAgents = 4096;

  /// `reachable`: the free space the team can reach (e.g. from a vehicle
  /// kind's reachability analysis). Metric (a) uses its grid (bounds and cell
  /// size; the metric uses 0.5 m cells); metric (b) uses 0.5 m cells
  /// over the same bounds. `sensor_range_m`: where rays are cut, metres,
  /// range (0, 1e4]. Throws std::invalid_argument for a range outside that, a
  /// mask without cells, or bounds too large for a 0.5 m VoxelMask (2^31 cells).
  /// `skip_observed_blocks`: a ray crosses blocks of 8^3 cells with nothing
  /// left to observe in one jump instead of cell by cell (the same cells are
  /// observed either way; false only to check that).
  GroundTruth(VoxelMask reachable, double sensor_range_m, bool skip_observed_blocks = true);

  /// Adds every ray of `scan` (points[i] seen from origins[i]). Rays with a
  /// non-finite end or zero length are skipped.
  /// Throws std::invalid_argument if points and origins differ in size.
  void add_scan(const Scan& scan);
  /// Adds rays [first, last) of `scan`, `last` clamped to its size (so that
  /// one scan's rays can be split between threads).
  /// Throws std::invalid_argument if points and origins differ in size.
  void add_rays(const Scan& scan, std::size_t first, std::size_t last);
  /// Adds one ray from `origin` to the return `point`.
  void add_ray(const core::Vec3& origin, const core::Vec3& point);

  /// Metric (a), m^3.
  double observed_free_m3() const;
  /// Metric (a) / reachable volume; 0 when nothing is reachable.
  double observed_fraction() const;
  /// Metric (b), m^3.
  double cmu_volume_m3() const;

  std::size_t observed_cell_count() const { return observed_cells_.load(); }
  std::size_t reachable_cell_count() const { return reachable_cells_; }
  std::size_t cmu_cell_count() const { return cmu_cells_.load(); }
  double reachable_m3() const;
  /// Whether cell `c` of the reachable mask's grid was observed (false
  /// outside the grid).
  bool observed(const Cell& c) const;
  /// The observed cells as a mask over the reachable mask's grid.
  VoxelMask observed_mask() const;
  /// Whether the CMU cell containing `p` holds a return.
  bool has_return_near(const core::Vec3& p) const;

  double sensor_range_m() const { return range_m_; }
  const VoxelMask& reachable() const { return reachable_; }

  /// Adds `metres` to `agent`'s distance travelled. Throws
  /// std::invalid_argument for a negative or non-finite distance or an agent
  /// index of kMaxAgents or more.
  void add_distance(std::size_t agent, double metres);
  /// Distance travelled by `agent` (0 for one never reported), metres.
  double distance_m(std::size_t agent) const;
  /// Distance travelled by all agents, metres.
  double total_distance_m() const;

  /// Appends the current values at `time_s` to the timeline and returns them.
  /// Throws std::invalid_argument for a non-finite time or one earlier than
  /// the previous sample's.
  GroundTruthSample sample(double time_s);
  const std::vector<GroundTruthSample>& timeline() const { return timeline_; }

 private:
  // Returns the number of cells it newly marked observed.
  std::size_t trace(const core::Vec3& origin, const core::Vec3& end, bool ends_at_surface);
  // Marks cell i's `bit` in `cells`; true if this call set it.
  static bool mark(std::vector<std::uint8_t>& cells, std::size_t i, std::uint8_t bit);

  static constexpr int kBlockBits = 3;  // blocks of 8 x 8 x 8 cells
  std::size_t block_of(const Cell& c) const;

  VoxelMask reachable_;
  double range_m_;
  bool skip_blocks_;
  Cell block_dims_ = Cell::Zero();
  // Per block: its reachable cells not yet observed (decremented atomically).
  std::vector<std::uint32_t> unobserved_in_block_;
  // Per cell of reachable_'s grid: bit 0 reachable, bit 1 observed.
  std::vector<std::uint8_t> state_;
  std::size_t reachable_cells_ = 0;
  std::atomic<std::size_t> observed_cells_{0};
  VoxelMask cmu_;  // the CMU cells' grid; their marks are in cmu_state_
  std::vector<std::uint8_t> cmu_state_;
  std::atomic<std::size_t> cmu_cells_{0};
  std::vector<double> distance_m_;
  std::vector<GroundTruthSample> timeline_;
};

}  // namespace sightline::sim
