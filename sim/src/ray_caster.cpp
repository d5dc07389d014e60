#include "sightline/sim/ray_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>

namespace sightline::sim {

namespace {

constexpr double kMaxCoordinate = 1e30;  // well inside float range
constexpr float kInf = std::numeric_limits<float>::infinity();

// Embree reports errors through a callback; it is kept here so that a failed
// call turns into an error value (construction) or std::logic_error (queries)
// instead of going unnoticed.
struct EmbreeErrorLog {
  std::atomic<bool> any{false};
  std::mutex mutex;
  RTCError first_code = RTC_ERROR_NONE;
  std::string first_message;
};

const char* embree_error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "none";
    case RTC_ERROR_UNKNOWN:
      return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unrecognised error";
}

void on_embree_error(void* user, RTCError code, const char* message) {
  auto* log = static_cast<EmbreeErrorLog*>(user);
  const std::lock_guard<std::mutex> lock(log->mutex);
  if (log->first_code == RTC_ERROR_NONE) {
    log->first_code = code;
    log->first_message = std::string("embree: ") + embree_error_name(code) + ": " +
                         (message != nullptr ? message : "(no message)");
  }
  log->any.store(true, std::memory_order_release);
}

core::Error to_error(RTCError code, const std::string& message) {
  const core::ErrorCode c = code == RTC_ERROR_OUT_OF_MEMORY ? core::ErrorCode::kLimitExceeded
                                                            : core::ErrorCode::kInvalidArgument;
  return core::make_error(c, message);
}

bool finite3(const core::Vec3f& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

}  // namespace

struct RayCaster::Impl {
  mutable EmbreeErrorLog errors;  // written by Embree's callback, also from const queries
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::size_t triangles = 0;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  // A committed scene does not fail on valid rays; if Embree still reports an
  // error during a query, the results are meaningless and that is a bug.
  void check_query() const {
    if (errors.any.load(std::memory_order_acquire)) {
      const std::lock_guard<std::mutex> lock(errors.mutex);
      throw std::logic_error("RayCaster query failed: " + errors.first_message);
    }
  }
};

core::Result<RayCaster> RayCaster::create(const core::TriangleMesh& mesh) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    return core::make_error(core::ErrorCode::kDegenerateInput,
                            "mesh needs at least one vertex and one triangle, got " +
                                std::to_string(mesh.vertices.size()) + " vertices and " +
                                std::to_string(mesh.triangles.size()) + " triangles");
  }
  if (mesh.vertices.size() > std::numeric_limits<std::uint32_t>::max() ||
      mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max()) {
    return core::make_error(core::ErrorCode::kLimitExceeded, "mesh has more than 2^32 elements");
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const core::Vec3& v = mesh.vertices[i];
    if (!v.allFinite()) {
      return core::make_error(core::ErrorCode::kNonFinite,
                              "vertex " + std::to_string(i) + " has a non-finite coordinate");
    }
    if (v.cwiseAbs().maxCoeff() > kMaxCoordinate) {
      return core::make_error(core::ErrorCode::kInvalidArgument,
                              "vertex " + std::to_string(i) + " lies beyond 1e30 m");
    }
  }
  const auto vertex_count = static_cast<std::int64_t>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (const std::int32_t index : mesh.triangles[i]) {
      if (index < 0 || index >= vertex_count) {
        return core::make_error(core::ErrorCode::kInvalidArgument,
                                "triangle " + std::to_string(i) + " has vertex index " +
                                    std::to_string(index) + " outside [0, " +
                                    std::to_string(vertex_count) + ")");
      }
    }
  }

  auto impl = std::make_unique<Impl>();
  // One build thread: the simulator runs many casters and parallelises above
  // them; with Embree's TBB tasking this also keeps it from starting a pool.
  impl->device = rtcNewDevice("threads=1");
  if (impl->device == nullptr) {
    const RTCError code = rtcGetDeviceError(nullptr);
    return to_error(code, std::string("embree: cannot create device: ") + embree_error_name(code));
  }
  rtcSetDeviceErrorFunction(impl->device, on_embree_error, &impl->errors);

  auto failed = [&impl]() { return impl->errors.any.load(std::memory_order_acquire); };
  auto error_value = [&impl]() {
    const std::lock_guard<std::mutex> lock(impl->errors.mutex);
    return to_error(impl->errors.first_code, impl->errors.first_message);
  };

  impl->scene = rtcNewScene(impl->device);
  if (impl->scene == nullptr || failed()) return error_value();
  // Robust traversal keeps shared edges watertight (no ray slips between two
  // triangles of a wall); a high-quality build pays off over millions of rays.
  rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry geometry = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  if (geometry == nullptr || failed()) return error_value();
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               mesh.vertices.size()));
  auto* indices = static_cast<std::uint32_t*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(std::uint32_t), mesh.triangles.size()));
  if (vertices == nullptr || indices == nullptr || failed()) {
    rtcReleaseGeometry(geometry);
    return error_value();
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = static_cast<float>(mesh.vertices[i][k]);
  }
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      indices[3 * i + k] = static_cast<std::uint32_t>(mesh.triangles[i][k]);
    }
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl->scene, geometry);
  rtcReleaseGeometry(geometry);  // the scene holds the reference now
  rtcCommitScene(impl->scene);
  if (failed()) return error_value();

  impl->triangles = mesh.triangles.size();
  return RayCaster(std::move(impl));
}

RayCaster::RayCaster(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

std::size_t RayCaster::triangle_count() const { return impl_->triangles; }

std::optional<double> RayCaster::cast(const core::Vec3& origin, const core::Vec3& unit_dir,
                                      double max_range) const {
  if (!origin.allFinite() || !unit_dir.allFinite() || !(max_range > 0.0)) return std::nullopt;
  const double norm = unit_dir.norm();
  if (!(norm > 0.0)) return std::nullopt;
  const core::Vec3 dir = unit_dir / norm;

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rayhit;
  rayhit.ray.org_x = static_cast<float>(origin.x());
  rayhit.ray.org_y = static_cast<float>(origin.y());
  rayhit.ray.org_z = static_cast<float>(origin.z());
  rayhit.ray.dir_x = static_cast<float>(dir.x());
  rayhit.ray.dir_y = static_cast<float>(dir.y());
  rayhit.ray.dir_z = static_cast<float>(dir.z());
  rayhit.ray.tnear = 0.0f;
  rayhit.ray.tfar = static_cast<float>(max_range);
  rayhit.ray.time = 0.0f;
  rayhit.ray.mask = 0xFFFFFFFFu;
  rayhit.ray.id = 0;
  rayhit.ray.flags = 0;
  rayhit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rayhit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rayhit);
  impl_->check_query();
  if (rayhit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return static_cast<double>(rayhit.ray.tfar);
}

void RayCaster::cast_batch(std::span<const core::Vec3f> origins, std::span<const core::Vec3f> dirs,
                           float max_range, std::span<float> out_distance) const {
  if (origins.size() != dirs.size() || origins.size() != out_distance.size()) {
    throw std::invalid_argument("RayCaster::cast_batch: spans differ in size (" +
                                std::to_string(origins.size()) + " origins, " +
                                std::to_string(dirs.size()) + " dirs, " +
                                std::to_string(out_distance.size()) + " outputs)");
  }
  const bool range_ok = max_range > 0.0f;  // false for NaN too
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;

  constexpr std::size_t kLanes = 16;
  alignas(64) int valid[kLanes];
  RTCRayHit16 packet;  // declared 64-byte aligned by Embree
  const std::size_t n = origins.size();
  for (std::size_t begin = 0; begin < n; begin += kLanes) {
    const std::size_t lanes = std::min(kLanes, n - begin);
    bool any_valid = false;
    for (std::size_t j = 0; j < kLanes; ++j) {
      const bool in_batch = j < lanes;
      const core::Vec3f o = in_batch ? origins[begin + j] : core::Vec3f::Zero();
      const core::Vec3f d = in_batch ? dirs[begin + j] : core::Vec3f::UnitX();
      const bool ok = in_batch && range_ok && finite3(o) && finite3(d);
      valid[j] = ok ? -1 : 0;
      any_valid = any_valid || ok;
      packet.ray.org_x[j] = ok ? o.x() : 0.0f;
      packet.ray.org_y[j] = ok ? o.y() : 0.0f;
      packet.ray.org_z[j] = ok ? o.z() : 0.0f;
      packet.ray.dir_x[j] = ok ? d.x() : 1.0f;
      packet.ray.dir_y[j] = ok ? d.y() : 0.0f;
      packet.ray.dir_z[j] = ok ? d.z() : 0.0f;
      packet.ray.tnear[j] = 0.0f;
      packet.ray.tfar[j] = ok ? max_range : 0.0f;
      packet.ray.time[j] = 0.0f;
      packet.ray.mask[j] = 0xFFFFFFFFu;
      packet.ray.id[j] = static_cast<unsigned>(j);
      packet.ray.flags[j] = 0;
      packet.hit.geomID[j] = RTC_INVALID_GEOMETRY_ID;
      packet.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
    }
    if (any_valid) rtcIntersect16(valid, impl_->scene, &context, &packet);
    for (std::size_t j = 0; j < lanes; ++j) {
      const bool hit = valid[j] != 0 && packet.hit.geomID[j] != RTC_INVALID_GEOMETRY_ID;
      out_distance[begin + j] = hit ? packet.ray.tfar[j] : kInf;
    }
  }
  impl_->check_query();
}

bool RayCaster::occluded(const core::Vec3& a, const core::Vec3& b, double end_margin_m) const {
  if (!a.allFinite() || !b.allFinite() || !std::isfinite(end_margin_m) || end_margin_m < 0.0) {
    throw std::invalid_argument(
        "RayCaster::occluded: endpoints must be finite and end_margin_m finite and >= 0");
  }
  const core::Vec3 diff = b - a;
  const double length = diff.norm();
  if (length <= 2.0 * end_margin_m || length == 0.0) return false;
  const core::Vec3 dir = diff / length;

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = static_cast<float>(a.x());
  ray.org_y = static_cast<float>(a.y());
  ray.org_z = static_cast<float>(a.z());
  ray.dir_x = static_cast<float>(dir.x());
  ray.dir_y = static_cast<float>(dir.y());
  ray.dir_z = static_cast<float>(dir.z());
  ray.tnear = static_cast<float>(end_margin_m);
  ray.tfar = static_cast<float>(length - end_margin_m);
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(impl_->scene, &context, &ray);
  impl_->check_query();
  // Embree marks an occluded ray by setting tfar to -inf.
  return ray.tfar == -kInf;
}

}  // namespace sightline::sim
