#pragma once

// A simulated world: the mesh the simulator ray casts and moves vehicles in,
// the explorable region, where vehicles start, and named places that tests
// and scripts use. Agents never see any of it: they plan from what they sense.

#include <string>
#include <vector>

#include "sightline/core/geometry.h"
#include "sightline/sim/pose.h"

namespace sightline::sim {

/// A named place in a generated world, for tests and scripted runs: e.g.
/// kind "floor" (a point on the walking surface of a level), "stair_bottom",
/// "stair_top", "shaft_bottom", "shaft_top", "door", "junction", "dead_end",
/// "ramp_bottom", "ramp_top". `level` numbers floors or mine levels from 0.
struct Landmark {
  std::string kind;
  core::Vec3 position = core::Vec3::Zero();
  int level = 0;
  int index = 0;  ///< which one of its kind on that level
};

/// Axis-aligned box, metres.
struct Bounds {
  core::Vec3 min = core::Vec3::Zero();
  core::Vec3 max = core::Vec3::Zero();
  bool contains(const core::Vec3& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
  core::Vec3 size() const { return max - min; }
};

struct World {
  /// "building", "mine", "office", or the mesh file's name.
  std::string name;
  /// Metres, z up.
  core::TriangleMesh mesh;
  /// The explorable region: ground truth and reachability count only what is
  /// inside it (open sides of a garage would otherwise make it unbounded).
  Bounds bounds;
  /// Vehicle base poses (on the ground for UGVs, in free space for UAVs).
  std::vector<Pose> ugv_starts;
  std::vector<Pose> uav_starts;
  /// Named places (generated worlds; empty for loaded meshes).
  std::vector<Landmark> landmarks;

  /// Landmarks of one kind, in order.
  std::vector<Landmark> landmarks_of(const std::string& kind) const {
    std::vector<Landmark> out;
    for (const Landmark& l : landmarks) {
      if (l.kind == kind) out.push_back(l);
    }
    return out;
  }
};

}  // namespace sightline::sim
