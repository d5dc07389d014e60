// JSON options: partial documents, unknown keys, types, ranges, shipped configs.
#include "sightline/core/options_json.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace sightline::core {
namespace {

std::string error_of(std::string_view json) {
  auto r = parse_pipeline_options(json);
  return r.ok() ? std::string("<ok>") : r.error().message;
}

TEST(OptionsJson, EmptyObjectGivesThePaperDefaults) {
  auto r = parse_pipeline_options("{}");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_DOUBLE_EQ(r->voxel_cache.voxel_size_m, 0.3);     // d_vox
  EXPECT_DOUBLE_EQ(r->point_set.max_range_m, 9.0);        // d_max
  EXPECT_DOUBLE_EQ(r->point_set.subsample_range_m, 1.5);  // eta_subsample
  EXPECT_DOUBLE_EQ(r->visibility.gamma, -0.018);          // gamma
  EXPECT_DOUBLE_EQ(r->discontinuity.long_edge_m, 0.8);    // eta_disc
  EXPECT_DOUBLE_EQ(r->segmentation.min_area_m2, 0.2);     // eta_area
  EXPECT_EQ(r->visibility.kernel, VisibilityKernel::kExponential);
}

TEST(OptionsJson, PartialDocumentOverridesOnlyItsKeys) {
  auto r = parse_pipeline_options(
      R"({"visibility": {"kernel": "spherical", "flip_radius_m": 500},
          "range_sphere": {"min_elevation_deg": -15, "max_elevation_deg": 15},
          "voxel_cache": {"max_voxels": 1000}})");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->visibility.kernel, VisibilityKernel::kSphericalFlip);
  EXPECT_DOUBLE_EQ(r->visibility.flip_radius_m, 500);
  EXPECT_DOUBLE_EQ(r->visibility.gamma, -0.018);
  EXPECT_DOUBLE_EQ(r->range_sphere.min_elevation_deg, -15);
  EXPECT_EQ(r->voxel_cache.max_voxels, 1000u);
}

TEST(OptionsJson, ErrorsNameTheKey) {
  EXPECT_EQ(error_of(R"({"visibility": {"gama": -0.02}})"), "visibility.gama: unknown key");
  EXPECT_EQ(error_of(R"({"visiblity": {}})"), "visiblity: unknown key");
  EXPECT_EQ(error_of(R"({"segmentation": {"min_area_m2": "big"}})"),
            "segmentation.min_area_m2: expected a number, got string");
  EXPECT_EQ(error_of(R"({"discontinuity": {"max_levels": 1.5}})"),
            "discontinuity.max_levels: expected an integer, got number");
  EXPECT_EQ(error_of(R"({"point_set": {"min_points_for_normal": -3}})"),
            "point_set.min_points_for_normal: integer out of range");
  EXPECT_EQ(error_of(R"({"point_set": {"exclude_back_facing": 1}})"),
            "point_set.exclude_back_facing: expected true or false, got number");
  EXPECT_EQ(error_of(R"({"visibility": {"kernel": "cubic"}})"),
            "visibility.kernel: unknown kernel 'cubic' (expected exponential or spherical)");
  EXPECT_EQ(error_of(R"({"range_sphere": 4})"), "range_sphere: expected an object, got number");
  EXPECT_EQ(error_of("[1, 2]"), "options: expected a JSON object, got array");
  // Out of range values are caught by validation, prefixed with the section.
  const std::string gamma = error_of(R"({"visibility": {"gamma": 0.5}})");
  EXPECT_EQ(gamma.rfind("visibility.gamma must be in [-1, 0)", 0), 0u) << gamma;
  const std::string voxel = error_of(R"({"voxel_cache": {"voxel_size_m": 0}})");
  EXPECT_EQ(voxel.rfind("voxel_cache.voxel_size_m", 0), 0u) << voxel;
  const std::string q = error_of(R"({"visibility": {"qhull_options": "Qt Tv"}})");
  EXPECT_NE(q.find("'Tv'"), std::string::npos) << q;
}

TEST(OptionsJson, MalformedJsonIsAParseError) {
  auto r = parse_pipeline_options(R"({"visibility": {"gamma": -0.02,}})");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kParse);
  EXPECT_NE(r.error().message.find("invalid JSON"), std::string::npos);
  EXPECT_FALSE(parse_pipeline_options("").ok());
  EXPECT_FALSE(parse_pipeline_options(R"({"point_set": {"max_range_m": NaN}})").ok());
}

TEST(OptionsJson, RoundTripKeepsEveryValue) {
  FrontierPipelineOptions o;
  o.voxel_cache.voxel_size_m = 0.25;
  o.point_set.exclude_back_facing = false;
  o.range_sphere.angular_spacing_deg = 3.0;
  o.visibility.kernel = VisibilityKernel::kSphericalFlip;
  o.visibility.qhull_options = "Qt";
  o.discontinuity.max_levels = 3;
  o.segmentation.diameter_limit_m = 2.5;
  auto back = parse_pipeline_options(to_json(o));
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(to_json(*back), to_json(o));
  EXPECT_EQ(back->visibility.qhull_options, "Qt");
  EXPECT_EQ(back->discontinuity.max_levels, 3);
}

TEST(OptionsJson, EveryShippedConfigLoads) {
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(SIGHTLINE_CONFIG_DIR)) {
    if (entry.path().extension() != ".json") continue;
    if (entry.path().filename().string().rfind("frontiers", 0) != 0) continue;
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    auto r = parse_pipeline_options(text.str());
    EXPECT_TRUE(r.ok()) << entry.path() << ": " << (r.ok() ? "" : r.error().message);
    ++loaded;
  }
  EXPECT_GE(loaded, 2);
}

}  // namespace
}  // namespace sightline::core
