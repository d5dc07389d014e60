#include "sightline/sim/building.h"
#include "generator_common.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "sightline/sim/random.h"
#include "sightline/sim/vehicle_limits.h"
#include "sightline/sim/worlds.h"

namespace sightline::sim {

using detail::bad_option;
using detail::in_closed;
using detail::sample_room_widths;

namespace {

using core::Vec3;

constexpr double kDoorMarginM = 0.3;            // door edge to a room's side wall, at least
constexpr double kHalfLandingThicknessM = 0.2;  // the half landings' slabs
constexpr double kSoffitThicknessM = 0.15;      // each step's thickness under its tread's back
constexpr double kGuardHeightM = 1.1;           // balustrade at the top floor's stair opening
constexpr double kGuardThicknessM = 0.1;
constexpr double kClutterGapM = 0.8;  // clutter keeps this far from walls and boxes, or is flush
constexpr double kMinHeadroomM = 2.0;
constexpr double kLandmarkHeightM = 1.0;  // doors, rooms: this far above their floor
constexpr double kStairLandmarkOffsetM = 0.3;
constexpr double kShaftLandmarkHeightM = 1.5;
constexpr double kStartSpacingM = 1.5;
constexpr double kMinRoomDepthM = 2.0;

// True when a span of `length` can be cut into a whole number of rooms whose
// widths all lie in [lo, hi].
bool rooms_fit(double length, double lo, double hi) {
  return length >= lo && std::ceil(length / hi - 1e-9) <= std::floor(length / lo + 1e-9);
}

// Room widths that sum to `length`, each in [lo, hi] (as in make_office_floor).
// Everything about the plan that follows from the options alone (the same on
// every floor and for every seed).
struct Plan {
  double o = 0.0;      // outer wall thickness
  double ti = 0.0;     // inner wall thickness
  double clear = 0.0;  // floor surface to ceiling
  int risers = 0;      // per storey
  int flight_risers = 0;
  double riser = 0.0;
  double run = 0.0;           // horizontal run of one flight
  double south_depth = 0.0;   // stairwell interior across y == south row depth
  double stair_length = 0.0;  // stairwell interior along x
  double corridor_y0 = 0.0;   // corridor free space
  double corridor_y1 = 0.0;
  double south_wall_y = 0.0;  // corridor wall centre planes
  double north_wall_y = 0.0;
  double north_y0 = 0.0;  // north rooms' free space in y
  double north_y1 = 0.0;
  double south_x0 = 0.0;  // span of the south row's rooms (faces)
  double south_x1 = 0.0;
  double north_x0 = 0.0;  // span of the north row's ordinary rooms (faces)
  double north_x1 = 0.0;
};

Plan make_plan(const BuildingOptions& b) {
  Plan p;
  p.o = b.outer_wall_thickness_m;
  p.ti = b.inner_wall_thickness_m;
  p.clear = b.floor_height_m - b.slab_thickness_m;
  p.risers = static_cast<int>(std::ceil(b.floor_height_m / b.max_riser_m - 1e-9));
  if (p.risers % 2 != 0) ++p.risers;
  p.flight_risers = p.risers / 2;
  p.riser = b.floor_height_m / p.risers;
  p.run = (p.flight_risers - 1) * b.tread_m;
  p.south_depth = 2.0 * b.stair_width_m + p.ti;  // two lanes and the spine wall
  p.stair_length = 2.0 * b.landing_length_m + p.run;
  p.south_wall_y = p.o + p.south_depth + 0.5 * p.ti;
  p.corridor_y0 = p.o + p.south_depth + p.ti;
  p.corridor_y1 = p.corridor_y0 + b.corridor_width_m;
  p.north_wall_y = p.corridor_y1 + 0.5 * p.ti;
  p.north_y0 = p.corridor_y1 + p.ti;
  p.north_y1 = b.width_m - p.o;
  p.south_x0 = b.stairwell_count == 2 ? p.o + p.stair_length + p.ti : p.o;
  p.south_x1 = b.length_m - p.o - p.stair_length - p.ti;
  p.north_x0 = p.o;
  p.north_x1 = b.length_m - p.o - b.shaft_room_width_m - p.ti;
  return p;
}

// A stairwell against the south outer wall, its near end (floor landings,
// corridor door) against an end wall of the building.
struct Stairwell {
  double near_x = 0.0;  // interior face at the near end
  double dir = 1.0;     // +1: the flights run from near to far along +x
  double run0 = 0.0;    // where the first flight starts
  double run1 = 0.0;    // where it ends (the half landing starts)
  double far_x = 0.0;   // interior face at the far end
};

Stairwell make_stairwell(const BuildingOptions& b, const Plan& p, bool east) {
  Stairwell s;
  s.near_x = east ? b.length_m - p.o : p.o;
  s.dir = east ? -1.0 : 1.0;
  s.run0 = s.near_x + s.dir * b.landing_length_m;
  s.run1 = s.run0 + s.dir * p.run;
  s.far_x = s.run1 + s.dir * b.landing_length_m;
  return s;
}

struct Room {
  double x0, x1, y0, y1;  // free interior
  bool north;
  double door_x = 0.0;
  double door_w = 0.0;
};

void add_landmark(World& w, const char* kind, const Vec3& p, int level, int index) {
  w.landmarks.push_back(Landmark{kind, p, level, index});
}

void append_box_between(core::TriangleMesh& mesh, double x0, double x1, double y0, double y1,
                        double z0, double z1) {
  append_box(mesh, Vec3(std::min(x0, x1), std::min(y0, y1), std::min(z0, z1)),
             Vec3(std::max(x0, x1), std::max(y0, y1), std::max(z0, z1)));
}

// Boxes against a room's back wall, at least kClutterGapM from the side walls
// and from each other unless flush with a side wall.
void append_clutter(core::TriangleMesh& mesh, std::mt19937_64& rng, const Room& r, double z,
                    int max_boxes) {
  const double depth = r.y1 - r.y0;
  const double max_box_depth = std::min(1.0, 0.3 * depth);
  const std::int64_t boxes = uniform_int(rng, 0, max_boxes);
  std::vector<std::pair<double, double>> placed;
  for (std::int64_t c = 0; c < boxes; ++c) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const double bw = uniform(rng, 0.5, 1.5);
      const double bd = uniform(rng, 0.4, std::max(0.4, max_box_depth));
      const double bh = uniform(rng, 0.5, 1.8);
      if (bw > r.x1 - r.x0 || bd > max_box_depth) continue;
      double bx = uniform(rng, r.x0, r.x1 - bw);
      if (bx - r.x0 < kClutterGapM) bx = r.x0;
      if (r.x1 - (bx + bw) < kClutterGapM) bx = r.x1 - bw;
      const double left = bx - r.x0;
      const double right = r.x1 - (bx + bw);
      if ((left > 0.0 && left < kClutterGapM) || (right > 0.0 && right < kClutterGapM)) continue;
      const bool too_close = std::any_of(placed.begin(), placed.end(), [&](const auto& q) {
        return bx < q.second + kClutterGapM && q.first < bx + bw + kClutterGapM;
      });
      if (too_close) continue;
      placed.emplace_back(bx, bx + bw);
      const double y_wall = r.north ? r.y1 : r.y0;
      const double y_in = r.north ? r.y1 - bd : r.y0 + bd;
      append_box_between(mesh, bx, bx + bw, y_wall, y_in, z, z + bh);
      break;
    }
  }
}

}  // namespace

core::Status validate(const BuildingOptions& b) {
  const UgvLimits ugv;
  const detail::OptionRange ranges[] = {
      {"floor_height_m", b.floor_height_m, 2.8, 6.0},
      {"slab_thickness_m", b.slab_thickness_m, 0.1, 0.6},
      {"length_m", b.length_m, 20.0, 200.0},
      {"width_m", b.width_m, 10.0, 60.0},
      {"outer_wall_thickness_m", b.outer_wall_thickness_m, 0.1, 1.0},
      {"inner_wall_thickness_m", b.inner_wall_thickness_m, 0.05, 0.5},
      {"corridor_width_m", b.corridor_width_m, 1.2, 6.0},
      {"min_room_width_m", b.min_room_width_m, 2.0, 30.0},
      {"max_room_width_m", b.max_room_width_m, 2.0, 30.0},
      {"min_door_width_m", b.min_door_width_m, 0.5, 3.0},
      {"max_door_width_m", b.max_door_width_m, 0.5, 3.0},
      {"narrow_door_fraction", b.narrow_door_fraction, 0.0, 1.0},
      {"door_height_m", b.door_height_m, 1.8, 6.0},
      {"stair_width_m", b.stair_width_m, 1.0, 3.0},
      {"max_riser_m", b.max_riser_m, 0.1, ugv.max_step_m},
      {"tread_m", b.tread_m, 0.2, 0.5},
      {"landing_length_m", b.landing_length_m, 1.2, 5.0},
      {"stair_door_width_m", b.stair_door_width_m, 1.0, 3.0},
      {"shaft_size_x_m", b.shaft_size_x_m, 1.5, 6.0},
      {"shaft_size_y_m", b.shaft_size_y_m, 1.5, 6.0},
      {"shaft_room_width_m", b.shaft_room_width_m, 3.5, 20.0},
      {"shaft_window_sill_m", b.shaft_window_sill_m, 0.5, 2.0},
      {"shaft_window_width_m", b.shaft_window_width_m, 1.0, 6.0},
      {"shaft_window_height_m", b.shaft_window_height_m, 1.0, 6.0},
  };
  if (auto st = detail::check_ranges(ranges); !st) return st;
  if (b.floor_count < 3 || b.floor_count > 12) {
    return bad_option("floor_count", "must be in [3, 12], got " + std::to_string(b.floor_count));
  }
  if (b.stairwell_count < 1 || b.stairwell_count > 2) {
    return bad_option("stairwell_count",
                      "must be 1 or 2, got " + std::to_string(b.stairwell_count));
  }
  if (b.max_clutter_per_room < 0 || b.max_clutter_per_room > 20) {
    return bad_option("max_clutter_per_room",
                      "must be in [0, 20], got " + std::to_string(b.max_clutter_per_room));
  }
  if (b.max_room_width_m < b.min_room_width_m) {
    return bad_option("max_room_width_m", "must be >= min_room_width_m");
  }
  if (b.min_door_width_m < ugv.width_m + 0.2 - 1e-12) {
    return bad_option("min_door_width_m", "must be at least UgvLimits width_m + 0.2 = " +
                                              std::to_string(ugv.width_m + 0.2));
  }
  if (b.max_door_width_m < b.min_door_width_m) {
    return bad_option("max_door_width_m", "must be >= min_door_width_m");
  }
  const Plan p = make_plan(b);
  if (p.clear < kMinHeadroomM + 0.2 || b.door_height_m > p.clear - 0.2) {
    return bad_option("door_height_m",
                      "must be at most floor_height_m - slab_thickness_m - 0.2 (and that "
                      "clearance at least 2.2 m)");
  }
  const double slope_deg = std::atan(b.max_riser_m / b.tread_m) * 180.0 / std::numbers::pi;
  if (slope_deg >= ugv.max_slope_deg) {
    return bad_option("tread_m", "gives a stair slope of " + std::to_string(slope_deg) +
                                     " degrees, not below UgvLimits max_slope_deg");
  }
  // Headroom over a tread: the flight a storey above (less a riser and the
  // soffit) and the top floor's guard (the slab's underside less a riser).
  if (b.floor_height_m - p.riser - kSoffitThicknessM < kMinHeadroomM ||
      p.clear - p.riser < kMinHeadroomM) {
    return bad_option("floor_height_m", "leaves less than 2 m of headroom over the stairs");
  }
  if (b.landing_length_m < b.stair_door_width_m + 0.4) {
    return bad_option("landing_length_m", "must be at least stair_door_width_m + 0.4");
  }
  if (b.shaft_room_width_m < b.shaft_size_x_m + 2.0 ||
      b.shaft_room_width_m < b.max_door_width_m + 2.0 * kDoorMarginM) {
    return bad_option("shaft_room_width_m",
                      "must be at least shaft_size_x_m + 2 and max_door_width_m + 0.6");
  }
  if (b.shaft_window_sill_m <= ugv.max_step_m) {
    return bad_option("shaft_window_sill_m", "must be above UgvLimits max_step_m");
  }
  if (b.shaft_window_width_m > b.shaft_size_x_m - 0.2) {
    return bad_option("shaft_window_width_m", "must be at most shaft_size_x_m - 0.2");
  }
  if (b.shaft_window_sill_m + b.shaft_window_height_m > p.clear - 0.2) {
    return bad_option("shaft_window_height_m",
                      "plus shaft_window_sill_m must stay 0.2 m below the ceiling");
  }
  if (b.max_door_width_m + 2.0 * kDoorMarginM > b.min_room_width_m - p.ti) {
    return bad_option("max_door_width_m",
                      "plus 0.6 m of margin must fit in min_room_width_m less a wall");
  }
  const double north_depth = p.north_y1 - p.north_y0;
  if (north_depth < b.shaft_size_y_m + p.ti + kMinRoomDepthM) {
    return bad_option("width_m",
                      "leaves the north rooms shallower than shaft_size_y_m + 2 m "
                      "(check corridor_width_m and stair_width_m)");
  }
  if (!rooms_fit(p.south_x1 - p.south_x0, b.min_room_width_m, b.max_room_width_m)) {
    return bad_option("length_m",
                      "leaves no whole number of south rooms between the "
                      "stairwells within [min_room_width_m, max_room_width_m]");
  }
  if (!rooms_fit(p.north_x1 - p.north_x0, b.min_room_width_m, b.max_room_width_m)) {
    return bad_option("length_m",
                      "leaves no whole number of north rooms beside the shaft "
                      "room within [min_room_width_m, max_room_width_m]");
  }
  return core::Ok{};
}

World make_building(const BuildingOptions& b, std::uint64_t seed) {
  if (const core::Status s = validate(b); !s.ok()) {
    throw std::invalid_argument("make_building: " + s.error().message);
  }
  std::mt19937_64 rng(seed);
  const Plan p = make_plan(b);
  const double o = p.o;
  const double ti = p.ti;
  const double t = b.slab_thickness_m;
  const double fh = b.floor_height_m;
  const double len = b.length_m;
  const double wid = b.width_m;
  const int floors = b.floor_count;
  const double top = floors * fh;

  World w;
  w.name = "building";
  core::TriangleMesh& mesh = w.mesh;
  w.bounds = Bounds{Vec3(0.0, 0.0, -t), Vec3(len, wid, top)};

  std::vector<Stairwell> stairs{make_stairwell(b, p, true)};
  if (b.stairwell_count == 2) stairs.push_back(make_stairwell(b, p, false));
  const double shaft_x0 = len - o - b.shaft_size_x_m;
  const double shaft_y0 = wid - o - b.shaft_size_y_m;
  const double lane_b0 = o;  // lane B (second flight) against the outer wall
  const double lane_a0 = o + b.stair_width_m + ti;
  const double lane_a_y = lane_a0 + 0.5 * b.stair_width_m;
  const double lane_b_y = lane_b0 + 0.5 * b.stair_width_m;

  // Shell: outer walls through every storey, ground slab, roof.
  for (const auto& [axis, offset, u_max] :
       {std::tuple{WallAxis::kX, 0.5 * o, len}, std::tuple{WallAxis::kX, wid - 0.5 * o, len},
        std::tuple{WallAxis::kY, 0.5 * o, wid}, std::tuple{WallAxis::kY, len - 0.5 * o, wid}}) {
    append_thick_wall(mesh, WallSpec{axis, offset, 0.0, u_max, -t, top, {}}, o);
  }
  append_slab(mesh, SlabSpec{0.0, len, 0.0, wid, -t, 0.0, {}});
  append_slab(mesh, SlabSpec{0.0, len, 0.0, wid, top - t, top, {}});

  // Stairwells: spine walls through the whole height; per storey two flights
  // and a half landing; a guard at the top floor's opening beside the landing.
  for (std::size_t si = 0; si < stairs.size(); ++si) {
    const Stairwell& s = stairs[si];
    append_box_between(mesh, s.run0, s.run1, lane_b0 + b.stair_width_m, lane_a0, 0.0, top - t);
    for (int storey = 0; storey + 1 < floors; ++storey) {
      const double z0 = storey * fh;
      const double z_half = z0 + p.flight_risers * p.riser;
      append_stair_flight(
          mesh, StairFlightSpec{Vec3(s.run0, lane_a_y, z0), Vec3(s.dir, 0.0, 0.0), b.stair_width_m,
                                p.flight_risers, p.riser, b.tread_m, kSoffitThicknessM});
      append_box_between(mesh, s.run1, s.far_x, lane_b0, lane_a0 + b.stair_width_m,
                         z_half - kHalfLandingThicknessM, z_half);
      append_stair_flight(
          mesh,
          StairFlightSpec{Vec3(s.run1, lane_b_y, z_half), Vec3(-s.dir, 0.0, 0.0), b.stair_width_m,
                          p.flight_risers, p.riser, b.tread_m, kSoffitThicknessM});
      const int index = 2 * static_cast<int>(si);
      const double back = kStairLandmarkOffsetM * s.dir;
      add_landmark(w, "stair_bottom", Vec3(s.run0 - back, lane_a_y, z0), storey, index);
      add_landmark(w, "stair_top", Vec3(s.run1 + back, lane_a_y, z_half), storey, index);
      add_landmark(w, "stair_bottom", Vec3(s.run1 + back, lane_b_y, z_half), storey, index + 1);
      add_landmark(w, "stair_top", Vec3(s.run0 - back, lane_b_y, z0 + fh), storey, index + 1);
    }
    const double z_top_floor = (floors - 1) * fh;
    append_box_between(mesh, s.run0, s.run0 + s.dir * kGuardThicknessM, lane_a0,
                       lane_a0 + b.stair_width_m, z_top_floor - t, z_top_floor + kGuardHeightM);
  }

  // Intermediate slabs with the stairwell and shaft openings.
  std::vector<SlabOpening> holes;
  for (const Stairwell& s : stairs) {
    holes.push_back(
        SlabOpening{std::min(s.run0, s.far_x), std::max(s.run0, s.far_x), o, o + p.south_depth});
  }
  holes.push_back(SlabOpening{shaft_x0, len - o, shaft_y0, wid - o});
  for (int k = 1; k < floors; ++k) {
    append_slab(mesh, SlabSpec{0.0, len, 0.0, wid, k * fh - t, k * fh, holes});
  }

  const double corridor_y = 0.5 * (p.corridor_y0 + p.corridor_y1);
  for (int k = 0; k < floors; ++k) {
    const double z = k * fh;
    const double ceiling = z + p.clear;
    add_landmark(w, "floor", Vec3(0.5 * len, corridor_y, z), k, 0);

    // This floor's rooms: widths along each row, then doors.
    std::vector<Room> rooms;
    for (const bool north : {false, true}) {
      const double x0 = north ? p.north_x0 : p.south_x0;
      const double x1 = north ? p.north_x1 : p.south_x1;
      const std::vector<double> widths =
          sample_room_widths(rng, x1 - x0, b.min_room_width_m, b.max_room_width_m);
      double bound = x0;
      for (std::size_t i = 0; i < widths.size(); ++i) {
        const double next = i + 1 == widths.size() ? x1 : bound + widths[i];
        Room r{};
        r.x0 = i == 0 ? bound : bound + 0.5 * ti;
        r.x1 = i + 1 == widths.size() ? next : next - 0.5 * ti;
        r.y0 = north ? p.north_y0 : o;
        r.y1 = north ? p.north_y1 : o + p.south_depth;
        r.north = north;
        rooms.push_back(r);
        bound = next;
      }
    }
    bool any_narrow = false;
    for (Room& r : rooms) {
      const bool narrow = uniform01(rng) < b.narrow_door_fraction;
      r.door_w = narrow ? b.min_door_width_m : uniform(rng, b.min_door_width_m, b.max_door_width_m);
      any_narrow = any_narrow || narrow;
    }
    if (!any_narrow) {
      const auto pick = uniform_int(rng, 0, static_cast<std::int64_t>(rooms.size()) - 1);
      rooms[static_cast<std::size_t>(pick)].door_w = b.min_door_width_m;
    }
    for (Room& r : rooms) {
      r.door_x =
          uniform(rng, r.x0 + kDoorMarginM + 0.5 * r.door_w, r.x1 - kDoorMarginM - 0.5 * r.door_w);
    }

    WallSpec south_wall{WallAxis::kX, p.south_wall_y, 0.5 * o, len - 0.5 * o, z, ceiling, {}};
    WallSpec north_wall{WallAxis::kX, p.north_wall_y, 0.5 * o, len - 0.5 * o, z, ceiling, {}};
    int door_index = 0;
    auto add_door = [&](WallSpec& wall, double x, double width) {
      wall.openings.push_back(
          WallOpening{x - 0.5 * width, x + 0.5 * width, z, z + b.door_height_m});
      add_landmark(w, "door", Vec3(x, wall.offset_m, z + kLandmarkHeightM), k, door_index++);
    };
    int room_index = 0;
    for (const Room& r : rooms) {
      add_door(r.north ? north_wall : south_wall, r.door_x, r.door_w);
      add_landmark(w, "room", Vec3(0.5 * (r.x0 + r.x1), 0.5 * (r.y0 + r.y1), z + kLandmarkHeightM),
                   k, room_index++);
      append_clutter(mesh, rng, r, z, b.max_clutter_per_room);
    }
    // Partitions between rooms: from the outer wall's centre plane into the
    // corridor wall's, so their ends are buried in both.
    for (std::size_t i = 1; i < rooms.size(); ++i) {
      if (rooms[i].north != rooms[i - 1].north) continue;
      const double x = rooms[i].x0 - 0.5 * ti;
      const double u0 = rooms[i].north ? p.north_wall_y : 0.5 * o;
      const double u1 = rooms[i].north ? wid - 0.5 * o : p.south_wall_y;
      append_thick_wall(mesh, WallSpec{WallAxis::kY, x, u0, u1, z, ceiling, {}}, ti);
    }
    // Stairwells: the far end wall and the corridor door onto the floor landing.
    for (const Stairwell& s : stairs) {
      append_thick_wall(
          mesh,
          WallSpec{
              WallAxis::kY, s.far_x + 0.5 * ti * s.dir, 0.5 * o, p.south_wall_y, z, ceiling, {}},
          ti);
      add_door(south_wall, s.near_x + 0.5 * b.landing_length_m * s.dir, b.stair_door_width_m);
    }
    // The shaft room: its partition, its door, the shaft's two inner walls
    // with the window (the outer walls close the other two sides).
    const double shaft_room_x0 = len - o - b.shaft_room_width_m;
    append_thick_wall(
        mesh,
        WallSpec{
            WallAxis::kY, shaft_room_x0 - 0.5 * ti, p.north_wall_y, wid - 0.5 * o, z, ceiling, {}},
        ti);
    const double shaft_door_w = b.max_door_width_m;
    add_door(north_wall,
             uniform(rng, shaft_room_x0 + kDoorMarginM + 0.5 * shaft_door_w,
                     len - o - kDoorMarginM - 0.5 * shaft_door_w),
             shaft_door_w);
    add_landmark(w, "room",
                 Vec3(0.5 * (shaft_room_x0 + len - o), 0.5 * (p.north_y0 + shaft_y0 - ti),
                      z + kLandmarkHeightM),
                 k, room_index++);
    append_thick_wall(
        mesh,
        WallSpec{WallAxis::kY, shaft_x0 - 0.5 * ti, shaft_y0 - ti, wid - 0.5 * o, z, ceiling, {}},
        ti);
    const double window_x = shaft_x0 + 0.5 * b.shaft_size_x_m;
    append_thick_wall(
        mesh,
        WallSpec{WallAxis::kX,
                 shaft_y0 - 0.5 * ti,
                 shaft_x0 - ti,
                 len - 0.5 * o,
                 z,
                 ceiling,
                 {WallOpening{window_x - 0.5 * b.shaft_window_width_m,
                              window_x + 0.5 * b.shaft_window_width_m, z + b.shaft_window_sill_m,
                              z + b.shaft_window_sill_m + b.shaft_window_height_m}}},
        ti);
    append_thick_wall(mesh, south_wall, ti);
    append_thick_wall(mesh, north_wall, ti);
  }

  const Vec3 shaft_axis(shaft_x0 + 0.5 * b.shaft_size_x_m, shaft_y0 + 0.5 * b.shaft_size_y_m, 0.0);
  add_landmark(w, "shaft_bottom", shaft_axis + Vec3(0.0, 0.0, kShaftLandmarkHeightM), 0, 0);
  add_landmark(w, "shaft_top",
               shaft_axis + Vec3(0.0, 0.0, (floors - 1) * fh + kShaftLandmarkHeightM), floors - 1,
               0);

  for (int i = 0; i < 6; ++i) {
    w.ugv_starts.push_back(Pose{Vec3(o + 1.0 + kStartSpacingM * i, corridor_y, 0.0), 0.0});
  }
  for (int i = 6; i < 8; ++i) {
    w.uav_starts.push_back(
        Pose{Vec3(o + 1.0 + kStartSpacingM * i, corridor_y, kLandmarkHeightM), 0.0});
  }
  return w;
}

}  // namespace sightline::sim
