#include "sightline/sim/world_registry.h"

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "sightline/sim/building.h"
#include "sightline/sim/mine.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim {

namespace {

World make_office_world(std::uint64_t seed) {
  const OfficeFloorOptions options;
  OfficeFloor f = make_office_floor(options, seed);
  World w;
  w.name = "office";
  w.mesh = std::move(f.mesh);
  w.bounds = Bounds{f.bounds_min, f.bounds_max};
  const std::vector<core::Vec3>& path = f.corridor_path;  // >= 30 points, 1 m apart by default
  auto on_floor = [](core::Vec3 p, double height) {
    p.z() = height;
    return p;
  };
  for (std::size_t i = 0; i < 5; ++i) {
    w.ugv_starts.push_back(Pose{on_floor(path[2 * i], 0.0), 0.0});
  }
  for (std::size_t i = 0; i < 2; ++i) {
    w.uav_starts.push_back(Pose{on_floor(path[11 + 2 * i], 1.0), 0.0});
  }
  w.landmarks.push_back(Landmark{"floor", on_floor(path[path.size() / 2], 0.0), 0, 0});
  for (std::size_t i = 0; i < f.doors.size(); ++i) {
    w.landmarks.push_back(
        Landmark{"door", on_floor(f.doors[i].center, 1.0), 0, static_cast<int>(i)});
  }
  return w;
}

}  // namespace

std::vector<std::string> world_names() { return {"building", "mine", "office"}; }

core::Result<World> make_named_world(std::string_view name, std::uint64_t seed) {
  if (name == "building") return make_building(BuildingOptions{}, seed);
  if (name == "mine") return make_mine(MineOptions{}, seed);
  if (name == "office") return make_office_world(seed);
  std::string known;
  for (const std::string& n : world_names()) known += (known.empty() ? "" : ", ") + n;
  return core::make_error(core::ErrorCode::kInvalidArgument,
                          "unknown world '" + std::string(name) + "'; known worlds: " + known);
}

}  // namespace sightline::sim
