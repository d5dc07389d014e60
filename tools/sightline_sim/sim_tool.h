#pragma once

// sightline-sim: worlds, scans and scripted trajectories from the command
// line. main.cpp parses arguments; this does the work.

#include <optional>
#include <string>
#include <vector>

#include "sightline/core/result.h"
#include "sightline/sim/lidar.h"
#include "sightline/sim/world.h"

namespace sightline::tools {

/// How a world is named on the command line: a generator name ("building",
/// "mine", "office") with a seed, or a mesh file with loading options.
struct WorldArgs {
  std::string world;       ///< name or path
  std::uint64_t seed = 1;  ///< generators only
  std::string up;          ///< "x", "y" or "z"; empty = trust the file
  double scale = 1.0;      ///< mesh files only
  std::string bounds;      ///< "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX" or empty
};

/// Builds or loads the world; bounds override what the generator or file gave.
core::Result<sim::World> resolve_world(const WorldArgs& args);

/// LiDAR presets: "vlp16" (level, fixed) and "vlp16-rotating" (tilted 45
/// degrees on a mount spinning at 0.5 Hz, like the paper's platforms).
core::Result<sim::LidarOptions> lidar_preset(const std::string& name);

/// Parses "X,Y,Z" or "X,Y,Z,YAW" (yaw in degrees).
core::Result<sim::Pose> parse_pose(const std::string& text);
/// Parses "X,Y,Z;X,Y,Z;..." into positions.
core::Result<std::vector<core::Vec3>> parse_waypoints(const std::string& text);
/// Parses "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX".
core::Result<sim::Bounds> parse_bounds(const std::string& text);

/// `sightline-sim world`: writes the world's mesh (.obj or .ply) and prints a
/// summary (triangles, bounds, starts, landmarks); with `reachability`, also
/// the free, UGV- and UAV-reachable volumes (placing default starts on worlds
/// that have none).
int run_world(const WorldArgs& world, const std::string& out, bool reachability = false,
              bool landmarks = false);

/// `sightline-sim scan`: one scan at a pose, written as PCD with per-point
/// origins and the pose in its header.
int run_scan(const WorldArgs& world, const std::string& pose, const std::string& lidar,
             std::uint64_t seed, const std::string& out);

/// `sightline-sim trajectory`: scans along waypoints at `speed_mps`, one per
/// LiDAR turn, written to `out_dir` as scan_NNNNNN.pcd plus trajectory.csv
/// (index, time, start and end pose of every scan).
int run_trajectory(const WorldArgs& world, const std::string& waypoints, double speed_mps,
                   const std::string& lidar, std::uint64_t seed, std::size_t max_scans,
                   const std::string& out_dir);

}  // namespace sightline::tools
