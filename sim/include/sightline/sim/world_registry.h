#pragma once

// Generated worlds by name, for tools and scripts (`sightline-sim world --name
// building`): each name maps to a generator with its default options.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sightline/core/result.h"
#include "sightline/sim/world.h"

namespace sightline::sim {

/// Names accepted by make_named_world(), in a fixed order: "building",
/// "mine", "office".
std::vector<std::string> world_names();

/// The world `name` generated with its default options and `seed`:
/// "building" (make_building), "mine" (make_mine) or "office"
/// (make_office_floor wrapped into a World: ugv_starts at five points of the
/// corridor path 2 m apart on the floor facing +x, two uav_starts 1 m above the
/// floor further along it; landmarks "floor" (the corridor's middle, on the
/// floor) and "door" (each door's centre, 1 m above the floor)). The same name
/// and seed give the same world. Errors: kInvalidArgument for any other name,
/// with a message listing the known ones.
core::Result<World> make_named_world(std::string_view name, std::uint64_t seed);

}  // namespace sightline::sim
