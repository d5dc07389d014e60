#pragma once

// A seeded procedural mine like the tunnel networks of the SubT circuits
// (paper, section I): on each level a grid of junctions joined by tunnels
// (3- and 4-way junctions, loops), dead-end drives, a capped portal drive where
// the vehicles start, and ramps down to the next level. Tunnels vary in width
// and height, with rectangular or arched profiles and optionally rough walls.
//
// Geometry: the free space is the union of one solid per tunnel (its profile
// swept along a straight axis, floor level across) and one per node (the
// profile turned about a vertical axis: a chamber at a junction, a rounded cap
// at a dead end), roughened by seeded noise, and meshed as the zero set of
// that union's signed distance on a grid of cell_size_m (surface nets). The
// surface is closed, consistently oriented with faces towards the free space,
// and edge-manifold. Floors are exactly flat on a level (z = level floor) and
// exactly planar along a ramp; the noise spares the floor and the lowest 0.3 m
// of the walls.
//
// Levels lie side by side along +x, each level_drop_m below the one before, so
// a ramp never passes over or under another tunnel.

#include <cstdint>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/core/result.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

/// Parameters of make_mine(). Lengths in metres.
struct MineOptions {
  /// Number of levels. Range [2, 4].
  int level_count = 2;
  /// Height of each level's floor below the previous level's. Range [3, 30].
  double level_drop_m = 8.0;
  /// Junctions per level on a jittered grid: columns along x, rows along y.
  /// Range [2, 5] each.
  int junction_columns = 3;
  int junction_rows = 2;
  /// Grid spacing of the junctions. Range [12, 60], and at least
  /// 2 * max_width_m + 2 * junction_jitter_m + 2 (a tunnel at least as long as
  /// it is wide between two chambers).
  double junction_spacing_m = 20.0;
  /// Each junction moves by up to this much along x and y (uniformly).
  /// Range [0, 0.2 * junction_spacing_m].
  double junction_jitter_m = 3.0;
  /// Ramps between consecutive levels: 1, or 2 (which closes a loop through
  /// both levels).
  int ramps_per_level_pair = 2;
  /// Slope of every ramp. Range (0, 15] degrees.
  double ramp_slope_deg = 12.0;
  /// Each tunnel's clear width (wall to wall at the floor) and height (floor
  /// to crown) are drawn uniformly from these ranges. Width range [2, 10],
  /// height range [2, 10].
  double min_width_m = 3.0;
  double max_width_m = 6.0;
  double min_height_m = 2.5;
  double max_height_m = 5.0;
  /// Share of tunnels with an arched roof (the rest are rectangular). Range [0, 1].
  double arched_fraction = 0.5;
  /// Amplitude of the seeded roughness of walls and roofs. Range [0, 0.5].
  double wall_roughness_m = 0.15;
  /// Size of the roughness's features. Range [0.5, 20].
  double roughness_wavelength_m = 2.0;
  /// Number of dead-end drives leaving the grid outwards (the portal drive
  /// not counted). Range [1, 32]; must not exceed the free outward slots of
  /// the grid (see validate()).
  int dead_end_count = 4;
  /// Length of each dead-end drive, node to node. Range [5, 60].
  double min_dead_end_length_m = 8.0;
  double max_dead_end_length_m = 14.0;
  /// Length of the portal drive (level 0, leaving the grid's west side), node
  /// to node. Range [15, 100].
  double portal_length_m = 20.0;
  /// Grid cell of the surface extraction. Range [0.1, 1], and at most
  /// min_width_m / 6.
  double cell_size_m = 0.3;
};

/// Checks every field's range and their relations (tunnels that fit between
/// junctions, enough outward slots for the dead ends, a grid of at most 6e7
/// cells); the message names the offending field.
core::Status validate(const MineOptions& options);

/// Cross-section of a tunnel.
enum class TunnelProfile {
  kRectangular,
  kArched,  ///< vertical walls under a half-ellipse roof
};

/// A node of the tunnel graph: a junction, a bend, a dead end or a ramp end.
struct MineNode {
  /// On the floor, at the node's centre.
  core::Vec3 floor_position = core::Vec3::Zero();
  int level = 0;
  /// Number of tunnels meeting here.
  int degree = 0;
  /// Radius of the node's chamber (or cap) around its vertical axis.
  double radius_m = 0.0;
};

/// A tunnel between two nodes.
struct MineTunnel {
  int from = 0;
  int to = 0;
  double width_m = 0.0;
  double height_m = 0.0;
  TunnelProfile profile = TunnelProfile::kRectangular;
  /// True for a ramp between two levels (from is on the upper level).
  bool ramp = false;
  /// Floor-level polyline from `from` to `to`: the two node centres, and for a
  /// ramp also the ends of its slope (it is flat within each end's chamber).
  std::vector<core::Vec3> centreline;
  /// Length of the centreline.
  double length_m = 0.0;
};

/// A generated mine: the world and the graph it was built from.
struct Mine {
  World world;
  std::vector<MineNode> nodes;
  std::vector<MineTunnel> tunnels;
  /// Index of the portal node (a dead end on level 0).
  int portal = 0;
  /// Sum of the tunnels' centreline lengths.
  double total_length_m = 0.0;
};

/// Generates the mine with its graph. World::name is "mine"; bounds are the
/// mesh's bounding box. ugv_starts: 5 poses on the portal drive's floor, 1.5 m
/// apart, facing into the mine; uav_starts: 2 poses further in, 1 m above the
/// floor. Landmarks: "floor" (one per level: a junction's centre on the floor),
/// "junction" (every node of degree 3 or more) and "dead_end" (degree 1, the
/// portal included) 1 m above the floor at the node's centre, "portal" (the
/// same point for the portal), "ramp_top" / "ramp_bottom" (on the flat floor
/// 0.5 m before each ramp's slope begins and after it ends, on its axis; level
/// = the ramp's upper level, index = which ramp between that level and the
/// next). The same options and seed give
/// the same mesh bit for bit. Throws std::invalid_argument if `options` fail
/// validate().
Mine make_mine_with_graph(const MineOptions& options, std::uint64_t seed);

/// make_mine_with_graph(options, seed).world.
World make_mine(const MineOptions& options, std::uint64_t seed);

}  // namespace sightline::sim
