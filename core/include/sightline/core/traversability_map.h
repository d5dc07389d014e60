#pragma once

// Where a ground robot can drive, from what it has sensed (the voxel cache),
// never from the world: the onboard local navigation the paper's UGVs relied
// on (III-C assumes "local navigation methods" find a feasible path).
//
// A multi-level 2.5-D elevation grid on the voxel grid's columns (the usual
// height-map approach, not surface normals: a 0.3 m voxel straddling a stair
// riser and its tread has a diagonal normal): the voxel means of a column are
// split into levels wherever the vertical gap between them exceeds the body's
// height; the top of each level is a ground cell (a floor, a tread, a ramp, a
// table top); the other voxels of the level are obstacles, except those within
// a step below its top (a riser, a curb). A ground cell is traversable when, at one of 3 x 3
// positions inside it, no obstacle lies within the footprint radius between a step above the cell
// and the body's height above it (so a 0.8 m door passes for a 0.6 m robot whatever the grid's
// phase); that position is the path's waypoint. Neighbouring cells connect when their heights
// differ by at most a step and the slope between them is drivable. Places the robot has itself
// stood on are ground too (the LiDAR does not see the floor right under a robot). A* finds paths.

#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <span>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/core/voxel_cache.h"

namespace sightline::core {

struct TraversabilityOptions {
  /// Cell size, metres, and the voxel size of the cache the map is built from
  /// (its own, finer than the frontier pipeline's d_vox = 0.3 m: a 0.3 m
  /// column can hold two stair risers; a 0.15 m one holds at most one).
  /// Range [0.05, 2].
  double cell_m = 0.15;
  /// Largest height difference between neighbouring cells, metres: the
  /// vehicle's step (UgvLimits::max_step_m). Range [0, 1].
  double max_step_m = 0.22;
  /// Steepest slope between neighbouring cell positions, degrees. Between
  /// cells on a stair a riser lies over a horizontal distance of about one
  /// cell, so this is a per-cell tolerance above the vehicle's 38 degrees.
  /// Range [0, 80].
  double max_slope_deg = 60.0;
  /// Free height the body needs above the ground, metres; also the vertical
  /// gap that separates two levels of a column. Range (0, 5].
  double body_height_m = 0.7;
  /// No obstacle within this horizontal distance of the cell centre, metres
  /// (half the robot's width). Range [0, 3].
  double footprint_radius_m = 0.3;
  /// The body tilts with a ramp or a stair: higher ground within the
  /// footprint is no obstacle when it rises no more than max_step_m plus this
  /// slope over its distance and ground at a height between lies halfway
  /// (a ramp; a box's top has none). The vehicle's climbable slope
  /// (UgvLimits::max_slope_deg). Without it, on a 32-degree stair the tread
  /// at the footprint's edge (0.38 m ahead, 0.24 m up) sealed most treads.
  /// Range [0, 80].
  double body_slope_deg = 38.0;
  /// Inflation (path cost near obstacles): a step onto a cell whose clear
  /// position has less than footprint_radius_m + inflation_m of clearance
  /// costs up to (1 + inflation_cost) times its length, rising linearly
  /// towards the footprint radius; lengths and bounds stay geometric. Paths
  /// keep off walls and cut no corners where there is room, and still pass
  /// a door that leaves the footprint little more than its radius. A bounded
  /// query that finds no path with it tries again without. Metres, range
  /// [0, 3] (0: no inflation), and no more than the clearance test reaches
  /// beyond the footprint radius (validate() says how far); factor, range
  /// [0, 100].
  double inflation_m = 0.15;
  double inflation_cost = 2.0;
  /// Largest number of cells A* expands per query. Range [1, 1e8].
  std::size_t max_expansions = 2'000'000;
  /// update() classifies again only the levels whose clearance test can have
  /// changed: new or moved levels, and levels with a changed obstacle or
  /// level within the footprint's reach and their body's height band. The
  /// result is the same as classifying every level of the region (a test
  /// checks it); on the building a late update spent most of its time
  /// classifying the other storeys' unchanged levels again. False classifies
  /// them all. True also skips the columns whose voxels are the same as at
  /// their last rebuild (the same means and flags, no footprint laid since):
  /// the other storeys and the rooms out of view, most of a late update on
  /// the building; only when max_step_m < body_height_m, which makes a
  /// rebuild idempotent (a footprint then merges into one sensed level at
  /// most). False rebuilds every column of the disc.
  bool incremental_classify = true;
};

Status validate(const TraversabilityOptions& options);

class TraversabilityMap {
 public:
  /// Throws std::invalid_argument on options that fail validate().
  explicit TraversabilityMap(const TraversabilityOptions& options = {});

  /// A level's clearance when no obstacle lies within the clearance test's
  /// reach, metres.
  static constexpr float kNoObstacle = 1e9f;

  const TraversabilityOptions& options() const { return options_; }

  /// Rebuilds the cells whose columns lie within `radius_m` of `center` from
  /// `voxel_means` (every voxel of the map's cache there, e.g.
  /// collect_means_in_range(center, radius_m + body_height_m)); cells
  /// elsewhere are kept.
  /// `flags`, when not empty, parallels `voxel_means` (the voxel_flags of
  /// VoxelCache::collect_means_in_range): a level's ground is then its
  /// highest voxel seen from above that is not a wall (kVertical) and, when
  /// it has no shape of its own (kSparse, kThin), does not top a wall rising
  /// more than max_step_m to it; the voxels over it are obstacles, and a
  /// level seen only from below (a slab's or a flight's underside) or only
  /// as a wall is all obstacle, never ground. Empty: every level's top is
  /// ground. A size mismatch, a
  /// radius outside [0, kMaxQueryRadiusM] or a centre not finite or beyond
  /// kMaxCoordinateM changes nothing.
  void update(std::span<const Vec3> voxel_means, const Vec3& center, double radius_m,
              std::span<const std::uint8_t> flags = {});

  /// Marks the place a robot stands on (its base, on the ground) as ground:
  /// every cell within the footprint radius, at the base's height. The cell
  /// holding the base is traversable from then on (the robot fitted there)
  /// unless forbid() is called on it later;
  /// the others under its body still need the clearance test (a robot that
  /// brushed a wall proves the floor beside it, not room for its centre).
  void add_footprint(const Vec3& base);

  /// The vehicle could not move its base to `p` (it was stopped by something
  /// the sensed map does not show, e.g. below the LiDAR's field of view, or a
  /// gap narrower than the map's clearance says): the cell there, on that
  /// level, stops being traversable, footprint or not, for good. Ignored for
  /// the cell holding `base` (where the vehicle stands). At most kMaxForbidden
  /// are kept, the oldest go first.
  void forbid(const Vec3& p, const Vec3& base);
  std::size_t forbidden_count() const { return forbidden_order_.size(); }
  static constexpr std::size_t kMaxForbidden = 4096;

  /// The traversable cell nearest to `p` (within max_distance_m in 3-D, the
  /// weighted distance below), as its ground point. With z_weight > 1 the
  /// height difference counts that many times (the paper's d_w weights z by two for UAVs): a stair
  /// tread beside a frontier beats the floor below it. z_weight below 1 or not finite: nullopt.
  std::optional<Vec3> nearest_traversable(const Vec3& p, double max_distance_m,
                                          double z_weight = 1.0) const;

  /// Whether the cell holding `p` has a traversable level within max_step_m
  /// of p.z(): a path's point (a level's clear position lies in its cell)
  /// is still on traversable ground. False for a point not finite.
  bool traversable_at(const Vec3& p) const;
  /// The clear position (as path() gives it) of the traversable level of
  /// the cell holding `p` within max_step_m of p.z(), or nullopt. It moves
  /// when an obstacle seen since leaves the old one too little room.
  std::optional<Vec3> clear_position_at(const Vec3& p) const;
  /// Whether the body fits with its centre at `p` on the traversable level
  /// of p's cell within max_step_m of p.z(): the base stood in that cell, or
  /// nothing classify() counts (obstacles and higher ground off a ramp in the
  /// body's band) lies within footprint_radius_m of p. A path's point
  /// handed over that no longer fits is lost; one whose clear position only
  /// moved is not. False for a point not finite or on no such level.
  bool fits_at(const Vec3& p) const;
  /// The clearance path() costs read for the traversable level of p's cell
  /// within max_step_m of p.z() (from its clear position to the nearest
  /// obstacle, kNoObstacle for none in reach or a cell the base stood in),
  /// or nullopt.
  std::optional<double> clearance_at(const Vec3& p) const;

  /// Appends the ground point of every traversable cell whose column lies
  /// within `radius_m` (horizontally) of `p` and whose height is within
  /// [min_z, max_z]. Order is deterministic for a given map. Nothing for a
  /// radius outside [0, kMaxQueryRadiusM] or a point not finite or beyond
  /// kMaxCoordinateM.
  static constexpr double kMaxQueryRadiusM = 100.0;
  static constexpr double kMaxCoordinateM = 1e6;
  void traversable_within(const Vec3& p, double radius_m, double min_z, double max_z,
                          std::vector<Vec3>& out) const;

  /// A* from the traversable cell nearest `from` to the one nearest `to`
  /// (both within `snap_m`); ground points, start first, the cheapest by
  /// length inflated near obstacles (inflation_m). Nullopt when there is no
  /// path, none of at most `max_length_m` (cells whose length so far plus
  /// the straight line to the goal exceeds it are not expanded: a bounded
  /// query stays cheap when the goal is unreachable), or the expansion limit
  /// is reached.
  std::optional<std::vector<Vec3>> path(
      const Vec3& from, const Vec3& to, double snap_m = 1.0,
      double max_length_m = std::numeric_limits<double>::infinity()) const;

  /// Appends the ground point of every traversable cell a path of at most
  /// `max_length_m` reaches from the cell nearest `from` (within `snap_m`),
  /// nearest first (Dijkstra, the same steps as path()).
  void reachable(const Vec3& from, double snap_m, double max_length_m,
                 std::vector<Vec3>& out) const;

  /// The cells a path reaches from the traversable cell nearest `from`
  /// (within `snap_m`), for many reachability questions from one place: an
  /// unbounded path(from, to, snap_m) exists exactly when reaches() says so
  /// (for a component of at most max_expansions cells; a larger one is cut
  /// there, as path() is). Valid until the map changes (revision()).
  struct Component {
    std::uint64_t revision = 0;
    std::unordered_set<std::uint64_t> cells;
  };
  Component component_of(const Vec3& from, double snap_m) const;
  /// Whether the traversable cell nearest `to` (within `snap_m`) is in
  /// `component`; false for a component of another revision.
  bool reaches(const Component& component, const Vec3& to, double snap_m) const;
  /// Counts the changes to the map (updates, footprints, forbidden cells).
  std::uint64_t revision() const { return revision_; }

  /// Length of path(from, to, snap_m, max_length_m), or nullopt.
  std::optional<double> path_length(
      const Vec3& from, const Vec3& to, double snap_m = 1.0,
      double max_length_m = std::numeric_limits<double>::infinity()) const;

  /// The lowest sensed surface over `p` (a ceiling, a slab, the flight
  /// above a stair): the lowest obstacle voxel higher than p.z() +
  /// body_height_m and at most up_to_m above p, over the 3 x 3 columns around
  /// p. Nullopt when none was sensed (open sky, a shaft, a stairwell's void)
  /// or p is not finite.
  std::optional<double> ceiling_over(const Vec3& p, double up_to_m = 10.0) const;

  std::size_t cell_count() const;
  std::size_t traversable_count() const;
  /// Levels whose clearance the last update() tested (incremental_classify
  /// skips the others).
  std::size_t tested_last_update() const { return tested_last_update_; }
  /// Columns the last update() rebuilt from its voxels (incremental_classify
  /// skips those whose voxels had not changed).
  std::size_t rebuilt_last_update() const { return rebuilt_last_update_; }

 private:
  struct Level {
    float z = 0.0f;
    float x = 0.0f, y = 0.0f;  // the clear position inside the cell (classify())
    bool footprint = false;    // under the robot's body: the ground is there
    bool center = false;       // the robot's base stood in this cell: it fits here
    bool traversable = false;  // computed by classify()
    bool fresh = true;         // not classified since it appeared or changed
    // From (x, y) to the nearest obstacle classify() counts, kNoObstacle for
    // none within its reach or for a cell the base stood in (it fits).
    float clearance = kNoObstacle;
  };
  using ColumnKey = std::uint64_t;
  ColumnKey key(std::int64_t ix, std::int64_t iy) const;
  std::int64_t column_index(double v) const;
  // Per column of a region, the heights at which obstacles or levels changed
  // (their least and greatest), grown by the footprint's reach (update()).
  struct ChangedHeights {
    std::int64_t x0 = 0, y0 = 0, w = 0, h = 0;
    std::vector<float> lo, hi;
    void add(std::int64_t ix, std::int64_t iy, float z);
    void grow(std::int64_t reach);
  };
  // The obstacles in the body's band over a level at height z of column
  // (ix, iy), within the footprint's reach: sensed obstacles and higher
  // ground not on a ramp, appended to `near`. obstacles_at(x, y) and
  // levels_at(x, y) give a column's (nullptr for none).
  template <typename Obstacles, typename Levels>
  void band_obstacles(std::int64_t ix, std::int64_t iy, float z, Obstacles&& obstacles_at,
                      Levels&& levels_at, std::vector<Vec3f>& near) const;
  // Returns how many levels it tested.
  std::size_t classify(std::int64_t ix0, std::int64_t iy0, std::int64_t ix1, std::int64_t iy1,
                       const ChangedHeights* changed = nullptr);
  struct CellRef {
    ColumnKey column;
    std::uint32_t level;
  };
  // The traversable level of p's cell within max_step_m of p.z(), or nullptr.
  const Level* traversable_level_at(const Vec3& p) const;
  // path()'s A* from a to b: step costs inflated by `weight` (0: none),
  // lengths bounded by max_length_m.
  std::optional<std::vector<Vec3>> path_search(const CellRef& a, const CellRef& b,
                                               double max_length_m, double weight) const;
  std::optional<CellRef> snap(const Vec3& p, double max_distance_m, double z_weight = 1.0) const;
  /// Calls visit(next, its ground point, step length) for every cell one
  /// step from `cell` (the neighbours, or the one beyond an unsensed column).
  template <typename F>
  void for_each_step(const CellRef& cell, F&& visit) const;

  TraversabilityOptions options_;
  // band_obstacles()'s ramp bound per cell offset (dx, dy) within the
  // footprint's reach: max_step_m + |(dx, dy)| cell_m tan(body_slope_deg)
  // (std::hypot per neighbouring level was a twentieth of classify()).
  std::int64_t ramp_reach_ = 0;
  std::vector<double> ramp_bound_;
  std::uint64_t revision_ = 0;
  // Ground levels per column and the obstacle heights per column (voxel means).
  std::unordered_map<ColumnKey, std::vector<Level>> ground_;
  std::unordered_map<ColumnKey, std::vector<Vec3f>> obstacles_;
  std::unordered_map<ColumnKey, std::vector<float>> forbidden_;  // heights, by forbid()
  std::deque<std::pair<ColumnKey, float>> forbidden_order_;
  std::size_t tested_last_update_ = 0;
  std::size_t rebuilt_last_update_ = 0;
  // Per column, a hash of the voxels it was last rebuilt from (update()).
  std::unordered_map<ColumnKey, std::uint64_t> input_hash_;
  bool is_forbidden(ColumnKey k, float z) const;
};

}  // namespace sightline::core
