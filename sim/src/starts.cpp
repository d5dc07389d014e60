#include "sightline/sim/starts.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

namespace sightline::sim {

core::Status place_default_starts(World& world, const WalkableSurface& surface,
                                  const RayCaster& caster, int ugvs, int uavs, const UavLimits& uav,
                                  double spacing_m, double uav_height_m) {
  if (ugvs < 0 || uavs < 0 || ugvs > 1000 || uavs > 1000 || !(spacing_m > 0.0) ||
      !(uav_height_m > 0.0)) {
    return core::make_error(
        core::ErrorCode::kInvalidArgument,
        "place_default_starts: counts in [0, 1000], positive spacing and height");
  }
  std::map<std::int32_t, std::size_t> sizes;
  for (const SurfaceCell& c : surface.cells()) {
    if (c.component >= 0) ++sizes[c.component];
  }
  if (sizes.empty()) {
    return core::make_error(core::ErrorCode::kDegenerateInput,
                            world.name + ": no traversable ground to start on");
  }
  const std::int32_t largest =
      std::max_element(sizes.begin(), sizes.end(), [](const auto& a, const auto& b) {
        return a.second < b.second;
      })->first;
  // Candidates: that component's cells, lowest first (ties by position, so
  // the choice is deterministic).
  std::vector<core::Vec3> candidates;
  for (const SurfaceCell& c : surface.cells()) {
    if (c.component == largest) candidates.push_back(c.point);
  }
  std::sort(candidates.begin(), candidates.end(), [](const core::Vec3& a, const core::Vec3& b) {
    if (std::abs(a.z() - b.z()) > 0.05) return a.z() < b.z();
    if (a.x() != b.x()) return a.x() < b.x();
    return a.y() < b.y();
  });
  const core::Vec3 centre = 0.5 * (world.bounds.min + world.bounds.max);
  auto facing = [&](const core::Vec3& p) {
    return std::atan2(centre.y() - p.y(), centre.x() - p.x());
  };
  const double lowest = candidates.front().z();
  std::vector<core::Vec3> chosen;
  for (const core::Vec3& p : candidates) {
    if (static_cast<int>(chosen.size()) >= std::max(ugvs, uavs)) break;
    if (p.z() > lowest + 0.5) break;  // stay on the lowest level
    bool far = true;
    for (const core::Vec3& q : chosen) far = far && (p - q).norm() >= spacing_m;
    if (far) chosen.push_back(p);
  }
  if (static_cast<int>(chosen.size()) < std::max(ugvs, uavs)) {
    return core::make_error(core::ErrorCode::kDegenerateInput,
                            world.name + ": room for only " + std::to_string(chosen.size()) +
                                " starts " + std::to_string(spacing_m) + " m apart");
  }
  if (world.ugv_starts.empty()) {
    for (int i = 0; i < ugvs; ++i) world.ugv_starts.push_back({chosen[i], facing(chosen[i])});
  }
  if (world.uav_starts.empty()) {
    // Above the UGV starts first, then above any other low ground cell.
    std::vector<core::Vec3> bases = chosen;
    for (const core::Vec3& p : candidates) {
      if (p.z() > lowest + 0.5) break;
      bases.push_back(p);
    }
    for (const core::Vec3& p : bases) {
      if (static_cast<int>(world.uav_starts.size()) >= uavs) break;
      const core::Vec3 air = p + core::Vec3(0, 0, uav_height_m);
      bool clear = true;
      for (const core::Vec3& d :
           {core::Vec3(1, 0, 0), core::Vec3(-1, 0, 0), core::Vec3(0, 1, 0), core::Vec3(0, -1, 0),
            core::Vec3(0, 0, 1), core::Vec3(0, 0, -1)}) {
        clear = clear && !caster.cast(air, d, 1.5 * uav.radius_m).has_value();
      }
      for (const Pose& q : world.uav_starts)
        clear = clear && (q.position - air).norm() >= spacing_m;
      if (clear) world.uav_starts.push_back({air, facing(air)});
    }
    if (static_cast<int>(world.uav_starts.size()) < uavs) {
      return core::make_error(core::ErrorCode::kDegenerateInput,
                              world.name + ": no clear air above the ground starts for the UAVs");
    }
  }
  return core::Ok{};
}

}  // namespace sightline::sim
