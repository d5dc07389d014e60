#include "sightline/core/visibility.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <unordered_set>

#include <libqhull_r/qhull_ra.h>

namespace sightline::core {

const char* to_string(VisibilityKernel k) {
  switch (k) {
    case VisibilityKernel::kExponential:
      return "exponential";
    case VisibilityKernel::kSphericalFlip:
      return "spherical";
  }
  return "unknown";
}

namespace {

const std::unordered_set<std::string>& allowed_qhull_tokens() {
  static const std::unordered_set<std::string> tokens = {"Qt",  "Q0",  "Q3", "Q5", "Q8",
                                                         "Q11", "Q12", "QJ", "Pp", "Qs"};
  return tokens;
}

Status validate_qhull_options(const std::string& opts) {
  std::istringstream in(opts);
  std::string tok;
  bool triangulated = false;
  while (in >> tok) {
    if (!allowed_qhull_tokens().contains(tok)) {
      return make_error(ErrorCode::kInvalidArgument,
                        "qhull_options: token '" + tok +
                            "' is not allowed (allowed: Qt Q0 Q3 Q5 Q8 Q11 Q12 QJ Pp Qs)");
    }
    if (tok == "Qt" || tok == "QJ") triangulated = true;
  }
  if (!triangulated) {
    return make_error(
        ErrorCode::kInvalidArgument,
        "qhull_options must contain Qt or QJ (triangulated output), got '" + opts + "'");
  }
  return Ok{};
}

// Captures qhull's error stream in memory so failures become error values.
class MemoryStream {
 public:
  MemoryStream() : file_(open_memstream(&buffer_, &size_)) {}
  ~MemoryStream() {
    if (file_ != nullptr) std::fclose(file_);
    std::free(buffer_);
  }
  MemoryStream(const MemoryStream&) = delete;
  MemoryStream& operator=(const MemoryStream&) = delete;
  FILE* file() const { return file_ != nullptr ? file_ : stderr; }
  std::string text() {
    if (file_ == nullptr) return {};
    std::fflush(file_);
    return std::string(buffer_, size_);
  }

 private:
  char* buffer_ = nullptr;
  std::size_t size_ = 0;
  FILE* file_ = nullptr;
};

// First qhull message line ("QH6154 qhull precision error: ...") for the error value.
std::string first_lines(const std::string& text, int lines) {
  std::string out;
  std::istringstream in(text);
  std::string line;
  while (lines > 0 && std::getline(in, line)) {
    if (line.empty()) continue;
    if (!out.empty()) out += " | ";
    out += line;
    --lines;
  }
  return out;
}

struct HullOutput {
  std::vector<std::int32_t> visible;
  std::vector<Triangle> triangles;
};

// Runs qhull over coords (n points plus the viewpoint at index n).
Result<HullOutput> run_qhull(std::vector<double> coords, int n, const std::string& opts) {
  qhT qh_storage;
  qhT* qh = &qh_storage;
  MemoryStream err;
  qh_zero(qh, err.file());
  std::string command = "qhull " + opts;
  const int exitcode =
      qh_new_qhull(qh, 3, n + 1, coords.data(), False, command.data(), nullptr, err.file());
  Result<HullOutput> result = HullOutput{};
  if (exitcode != 0) {
    result = make_error(ErrorCode::kHullFailure,
                        "qhull failed (" + opts + "): " + first_lines(err.text(), 2));
  } else {
    HullOutput& out = result.value();
    vertexT* vertex = nullptr;
    FORALLvertices {
      const int id = qh_pointid(qh, vertex->point);
      if (id >= 0 && id < n) out.visible.push_back(id);
    }
    std::sort(out.visible.begin(), out.visible.end());
    facetT* facet = nullptr;
    bool non_simplicial = false;
    FORALLfacets {
      if (!facet->simplicial || qh_setsize(qh, facet->vertices) != 3) {
        non_simplicial = true;
        break;
      }
      vertexT* vp[3];
      for (int k = 0; k < 3; ++k) vp[k] = static_cast<vertexT*>(facet->vertices->e[k].p);
      int ids[3];
      bool touches_viewpoint = false;
      for (int k = 0; k < 3; ++k) {
        ids[k] = qh_pointid(qh, vp[k]->point);
        if (ids[k] == n) touches_viewpoint = true;
      }
      if (touches_viewpoint) continue;
      const double* a = vp[0]->point;
      const double* b = vp[1]->point;
      const double* c = vp[2]->point;
      const Vec3 e1(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
      const Vec3 e2(c[0] - a[0], c[1] - a[1], c[2] - a[2]);
      const Vec3 fn(facet->normal[0], facet->normal[1], facet->normal[2]);
      // Outward in kernel space means the original triangle faces away from
      // the viewpoint (the radial map keeps det[a, b, c]); reverse it.
      if (e1.cross(e2).dot(fn) > 0.0) std::swap(ids[1], ids[2]);
      out.triangles.push_back({ids[0], ids[1], ids[2]});
    }
    if (non_simplicial) {
      result = make_error(ErrorCode::kHullFailure,
                          "qhull (" + opts + ") returned a non-simplicial facet");
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0;
  int totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  return result;
}

}  // namespace

Status validate(const VisibilityOptions& o) {
  auto bad = [](const std::string& m) { return make_error(ErrorCode::kInvalidArgument, m); };
  if (!(o.gamma >= -1.0 && o.gamma < 0.0)) {
    return bad("gamma must be in [-1, 0), got " + std::to_string(o.gamma));
  }
  if (!(o.flip_radius_m >= 0.0 && std::isfinite(o.flip_radius_m))) {
    return bad("flip_radius_m must be >= 0 (0 = automatic), got " +
               std::to_string(o.flip_radius_m));
  }
  if (!(o.flip_radius_factor > 1.0 && o.flip_radius_factor <= 1e6)) {
    return bad("flip_radius_factor must be in (1, 1e6], got " +
               std::to_string(o.flip_radius_factor));
  }
  if (!(o.min_point_distance_m > 0.0 && o.min_point_distance_m < 1.0)) {
    return bad("min_point_distance_m must be in (0, 1), got " +
               std::to_string(o.min_point_distance_m));
  }
  if (o.max_points < 4 || o.max_points > 50'000'000) {
    return bad("max_points must be in [4, 5e7], got " + std::to_string(o.max_points));
  }
  return validate_qhull_options(o.qhull_options);
}

Result<std::vector<Vec3>> transform_points(std::span<const Vec3> points, const Vec3& viewpoint,
                                           const VisibilityOptions& o) {
  if (auto st = validate(o); !st) return st.error();
  if (!viewpoint.allFinite()) {
    return make_error(ErrorCode::kNonFinite, "viewpoint has a non-finite coordinate");
  }
  if (points.size() > o.max_points) {
    return make_error(
        ErrorCode::kLimitExceeded,
        "too many points: " + std::to_string(points.size()) + " > " + std::to_string(o.max_points));
  }
  double max_dist = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return make_error(ErrorCode::kNonFinite,
                        "point " + std::to_string(i) + " has a non-finite coordinate");
    }
    const double d = (points[i] - viewpoint).norm();
    if (d < o.min_point_distance_m) {
      return make_error(ErrorCode::kDegenerateInput, "point " + std::to_string(i) +
                                                         " lies at the viewpoint (distance " +
                                                         std::to_string(d) + " m)");
    }
    max_dist = std::max(max_dist, d);
  }
  double radius = o.flip_radius_m;
  if (o.kernel == VisibilityKernel::kSphericalFlip) {
    if (radius == 0.0) radius = o.flip_radius_factor * max_dist;
    if (!(radius > max_dist)) {
      return make_error(ErrorCode::kInvalidArgument,
                        "flip radius " + std::to_string(radius) +
                            " m must exceed the largest distance from the viewpoint, " +
                            std::to_string(max_dist) + " m");
    }
  }
  std::vector<Vec3> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 rel = points[i] - viewpoint;
    const double d = rel.norm();
    const double scale = o.kernel == VisibilityKernel::kExponential ? std::pow(d, o.gamma) / d
                                                                    : (2.0 * radius - d) / d;
    out[i] = rel * scale;
  }
  return out;
}

Result<VisibilityResult> compute_visibility(std::span<const Vec3> points, const Vec3& viewpoint,
                                            const VisibilityOptions& o) {
  if (points.size() < 4) {
    return make_error(ErrorCode::kDegenerateInput,
                      "visibility needs at least 4 points, got " + std::to_string(points.size()));
  }
  auto transformed = transform_points(points, viewpoint, o);
  if (!transformed) return transformed.error();
  const int n = static_cast<int>(points.size());
  std::vector<double> coords(3 * (points.size() + 1), 0.0);  // viewpoint last, at the origin
  for (int i = 0; i < n; ++i) {
    coords[3 * i + 0] = (*transformed)[i].x();
    coords[3 * i + 1] = (*transformed)[i].y();
    coords[3 * i + 2] = (*transformed)[i].z();
  }
  std::string used = o.qhull_options;
  auto hull = run_qhull(coords, n, used);
  if (!hull && used != "Qt") {
    used = "Qt";
    auto retry = run_qhull(std::move(coords), n, used);
    if (retry) {
      hull = std::move(retry);
    } else {
      return make_error(ErrorCode::kHullFailure,
                        hull.error().message + "; retry: " + retry.error().message);
    }
  }
  if (!hull) return hull.error();
  VisibilityResult r;
  r.visible = std::move(hull->visible);
  r.triangles = std::move(hull->triangles);
  r.qhull_options_used = used;
  return r;
}

}  // namespace sightline::core
