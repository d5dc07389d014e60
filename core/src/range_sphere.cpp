#include "sightline/core/range_sphere.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace sightline::core {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

double wrap_pi(double a) {
  a = std::fmod(a + std::numbers::pi, 2.0 * std::numbers::pi);
  if (a < 0) a += 2.0 * std::numbers::pi;
  return a - std::numbers::pi;
}

bool full_azimuth(const RangeSphereOptions& o) {
  return o.max_azimuth_deg - o.min_azimuth_deg >= 360.0 - 1e-9;
}
}  // namespace

Status validate(const RangeSphereOptions& o) {
  auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidArgument, what); };
  if (!(o.angular_spacing_deg >= 0.5 && o.angular_spacing_deg <= 30.0)) {
    return bad("angular_spacing_deg must be in [0.5, 30], got " +
               std::to_string(o.angular_spacing_deg));
  }
  if (!(o.min_elevation_deg >= -90.0 && o.max_elevation_deg <= 90.0 &&
        o.min_elevation_deg < o.max_elevation_deg)) {
    return bad(
        "min_elevation_deg, max_elevation_deg must satisfy -90 <= min_elevation_deg < "
        "max_elevation_deg <= 90");
  }
  if (!(o.min_azimuth_deg >= -180.0 && o.max_azimuth_deg <= 180.0 &&
        o.min_azimuth_deg < o.max_azimuth_deg)) {
    return bad(
        "min_azimuth_deg, max_azimuth_deg must satisfy -180 <= min_azimuth_deg < max_azimuth_deg "
        "<= 180");
  }
  return Ok{};
}

bool in_sensor_band(const Vec3& d, const RangeSphereOptions& o, double heading_rad) {
  const double n = d.norm();
  if (!(n > 0.0)) return false;
  const double el = std::asin(std::clamp(d.z() / n, -1.0, 1.0));
  if (el < o.min_elevation_deg * kDeg - 1e-12 || el > o.max_elevation_deg * kDeg + 1e-12) {
    return false;
  }
  if (full_azimuth(o)) return true;
  const double az = wrap_pi(std::atan2(d.y(), d.x()) - heading_rad);
  return az >= o.min_azimuth_deg * kDeg - 1e-12 && az <= o.max_azimuth_deg * kDeg + 1e-12;
}

std::vector<Vec3> sample_range_sphere(const Vec3& center, double radius_m,
                                      const RangeSphereOptions& o, double heading_rad) {
  if (auto st = validate(o); !st) throw std::invalid_argument(st.error().message);
  if (!(radius_m > 0.0) || !center.allFinite()) {
    throw std::invalid_argument("sample_range_sphere: radius must be positive, centre finite");
  }
  const double step = o.angular_spacing_deg * kDeg;
  const double el0 = o.min_elevation_deg * kDeg;
  const double el1 = o.max_elevation_deg * kDeg;
  const int rings = std::max(1, static_cast<int>(std::ceil((el1 - el0) / step)));
  const bool full = full_azimuth(o);
  const double az0 = o.min_azimuth_deg * kDeg;
  const double az1 = o.max_azimuth_deg * kDeg;

  std::vector<Vec3> out;
  out.reserve(static_cast<std::size_t>(4.0 * std::numbers::pi / (step * step)) + 8);
  for (int r = 0; r <= rings; ++r) {
    const double el = el0 + (el1 - el0) * r / rings;
    const double c = std::cos(el);
    const double s = std::sin(el);
    if (c < 1e-9) {  // a pole: one sample
      out.push_back(center + radius_m * Vec3(0.0, 0.0, s > 0 ? 1.0 : -1.0));
      continue;
    }
    const double offset = (r % 2 == 1) ? 0.5 : 0.0;
    if (full) {
      const int n = std::max(3, static_cast<int>(std::ceil(2.0 * std::numbers::pi * c / step)));
      for (int k = 0; k < n; ++k) {
        const double az = heading_rad + 2.0 * std::numbers::pi * (k + offset) / n;
        out.push_back(center + radius_m * Vec3(c * std::cos(az), c * std::sin(az), s));
      }
    } else {
      // Band edges included exactly: the field-of-view edge carries samples.
      const int n = std::max(1, static_cast<int>(std::ceil((az1 - az0) * c / step)));
      for (int k = 0; k <= n; ++k) {
        const double t = (k == 0 || k == n) ? k : k + offset;
        const double az = heading_rad + az0 + (az1 - az0) * std::min(t, double(n)) / n;
        out.push_back(center + radius_m * Vec3(c * std::cos(az), c * std::sin(az), s));
      }
    }
  }
  return out;
}

}  // namespace sightline::core
