#include "sightline/core/options_json.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <type_traits>

namespace sightline::core {

namespace {

using Json = nlohmann::json;

// One list of fields per options struct, shared by the reader and the writer.
template <typename V>
void fields(VoxelCacheOptions& o, V& v) {
  v("voxel_size_m", o.voxel_size_m);
  v("max_voxels", o.max_voxels);
}
template <typename V>
void fields(PointSetOptions& o, V& v) {
  v("max_range_m", o.max_range_m);
  v("subsample_range_m", o.subsample_range_m);
  v("min_range_m", o.min_range_m);
  v("min_points_for_normal", o.min_points_for_normal);
  v("exclude_back_facing", o.exclude_back_facing);
}
template <typename V>
void fields(RangeSphereOptions& o, V& v) {
  v("angular_spacing_deg", o.angular_spacing_deg);
  v("min_elevation_deg", o.min_elevation_deg);
  v("max_elevation_deg", o.max_elevation_deg);
  v("min_azimuth_deg", o.min_azimuth_deg);
  v("max_azimuth_deg", o.max_azimuth_deg);
}
template <typename V>
void fields(VisibilityOptions& o, V& v) {
  v("kernel", o.kernel);
  v("gamma", o.gamma);
  v("flip_radius_m", o.flip_radius_m);
  v("flip_radius_factor", o.flip_radius_factor);
  v("qhull_options", o.qhull_options);
  v("min_point_distance_m", o.min_point_distance_m);
  v("max_points", o.max_points);
}
template <typename V>
void fields(DiscontinuityOptions& o, V& v) {
  v("long_edge_m", o.long_edge_m);
  v("max_levels", o.max_levels);
  v("surface_check_radius_m", o.surface_check_radius_m);
}
template <typename V>
void fields(SegmentationOptions& o, V& v) {
  v("diameter_limit_m", o.diameter_limit_m);
  v("min_area_m2", o.min_area_m2);
  v("grow_through_shared_vertex", o.grow_through_shared_vertex);
}
template <typename V>
void sections(FrontierPipelineOptions& o, V& v) {
  v("voxel_cache", o.voxel_cache);
  v("point_set", o.point_set);
  v("range_sphere", o.range_sphere);
  v("visibility", o.visibility);
  v("discontinuity", o.discontinuity);
  v("segmentation", o.segmentation);
}

const char* type_name(const Json& j) { return j.type_name(); }

// Reads the fields of one section; remembers the first error.
class FieldReader {
 public:
  FieldReader(const Json& object, std::string path, std::string& error)
      : object_(object), path_(std::move(path)), error_(error) {}

  template <typename T>
  void operator()(const char* key, T& field) {
    seen_.insert(key);
    if (!error_.empty() || !object_.contains(key)) return;
    read(object_.at(key), path_ + "." + key, field);
  }

  void check_unknown() {
    if (!error_.empty()) return;
    for (auto it = object_.begin(); it != object_.end(); ++it) {
      if (!seen_.contains(it.key())) {
        error_ = path_ + "." + it.key() + ": unknown key";
        return;
      }
    }
  }

 private:
  void fail(const std::string& path, const std::string& what) { error_ = path + ": " + what; }

  void read(const Json& j, const std::string& path, double& out) {
    if (!j.is_number()) return fail(path, std::string("expected a number, got ") + type_name(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) return fail(path, "expected a finite number");
    out = v;
  }
  void read(const Json& j, const std::string& path, bool& out) {
    if (!j.is_boolean())
      return fail(path, std::string("expected true or false, got ") + type_name(j));
    out = j.get<bool>();
  }
  void read(const Json& j, const std::string& path, std::string& out) {
    if (!j.is_string()) return fail(path, std::string("expected a string, got ") + type_name(j));
    out = j.get<std::string>();
  }
  void read(const Json& j, const std::string& path, VisibilityKernel& out) {
    if (!j.is_string()) return fail(path, std::string("expected a string, got ") + type_name(j));
    auto k = parse_kernel(j.get<std::string>());
    if (!k) return fail(path, k.error().message);
    out = *k;
  }
  template <typename I>
  requires std::is_integral_v<I>
  void read(const Json& j, const std::string& path, I& out) {
    if (!j.is_number_integer() && !j.is_number_unsigned()) {
      return fail(path, std::string("expected an integer, got ") + type_name(j));
    }
    if (j.is_number_unsigned()) {
      const auto v = j.get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(std::numeric_limits<I>::max())) {
        return fail(path, "integer out of range");
      }
      out = static_cast<I>(v);
      return;
    }
    const auto v = j.get<std::int64_t>();
    if (v < static_cast<std::int64_t>(std::numeric_limits<I>::min()) ||
        (v > 0 && static_cast<std::uint64_t>(v) >
                      static_cast<std::uint64_t>(std::numeric_limits<I>::max()))) {
      return fail(path, "integer out of range");
    }
    out = static_cast<I>(v);
  }

  const Json& object_;
  std::string path_;
  std::string& error_;
  std::set<std::string> seen_;
};

class SectionReader {
 public:
  SectionReader(const Json& root, std::string& error) : root_(root), error_(error) {}

  template <typename S>
  void operator()(const char* name, S& section) {
    seen_.insert(name);
    if (!error_.empty() || !root_.contains(name)) return;
    const Json& j = root_.at(name);
    if (!j.is_object()) {
      error_ = std::string(name) + ": expected an object, got " + type_name(j);
      return;
    }
    FieldReader reader(j, name, error_);
    fields(section, reader);
    reader.check_unknown();
  }

  void check_unknown() {
    if (!error_.empty()) return;
    for (auto it = root_.begin(); it != root_.end(); ++it) {
      if (!seen_.contains(it.key())) {
        error_ = it.key() + ": unknown key";
        return;
      }
    }
  }

 private:
  const Json& root_;
  std::string& error_;
  std::set<std::string> seen_;
};

class FieldWriter {
 public:
  explicit FieldWriter(Json& object) : object_(object) {}
  template <typename T>
  void operator()(const char* key, T& field) {
    if constexpr (std::is_same_v<T, VisibilityKernel>) {
      object_[key] = to_string(field);
    } else {
      object_[key] = field;
    }
  }

 private:
  Json& object_;
};

class SectionWriter {
 public:
  explicit SectionWriter(Json& root) : root_(root) {}
  template <typename S>
  void operator()(const char* name, S& section) {
    Json j = Json::object();
    FieldWriter w(j);
    fields(section, w);
    root_[name] = std::move(j);
  }

 private:
  Json& root_;
};

}  // namespace

Result<VisibilityKernel> parse_kernel(std::string_view name) {
  if (name == "exponential") return VisibilityKernel::kExponential;
  if (name == "spherical") return VisibilityKernel::kSphericalFlip;
  return make_error(ErrorCode::kParse, "unknown kernel '" + std::string(name) +
                                           "' (expected exponential or spherical)");
}

Result<FrontierPipelineOptions> parse_pipeline_options(std::string_view text,
                                                       const FrontierPipelineOptions& base) {
  Json root = Json::parse(text, nullptr, /*allow_exceptions=*/false, /*ignore_comments=*/false);
  if (root.is_discarded()) {
    // Parse again with exceptions for the position of the problem.
    try {
      const Json again = Json::parse(text);
      (void)again;
    } catch (const Json::parse_error& e) {
      return make_error(ErrorCode::kParse, std::string("invalid JSON: ") + e.what());
    }
    return make_error(ErrorCode::kParse, "invalid JSON");
  }
  if (!root.is_object()) {
    return make_error(ErrorCode::kParse,
                      std::string("options: expected a JSON object, got ") + root.type_name());
  }
  FrontierPipelineOptions out = base;
  std::string error;
  SectionReader reader(root, error);
  sections(out, reader);
  reader.check_unknown();
  if (!error.empty()) return make_error(ErrorCode::kParse, error);
  if (auto st = validate(out); !st) return st.error();
  return out;
}

std::string to_json(const FrontierPipelineOptions& options) {
  FrontierPipelineOptions copy = options;
  Json root = Json::object();
  SectionWriter w(root);
  sections(copy, w);
  return root.dump(2);
}

}  // namespace sightline::core
