#pragma once

// sightline-frontiers: single-viewpoint visibility and frontiers of a point
// cloud file. main.cpp parses arguments; this does the work.

#include <optional>
#include <string>

#include "sightline/core/frontier_pipeline.h"
#include "sightline/core/geometry.h"
#include "sightline/core/result.h"

namespace sightline::tools {

struct FrontiersToolArgs {
  std::string cloud_path;
  core::Vec3 viewpoint = core::Vec3::Zero();
  core::FrontierPipelineOptions options;
  bool visibility_only = false;
  std::string json_path;  ///< empty: none; "-": stdout
  std::string mesh_path;  ///< empty: none
};

/// Parses "X,Y,Z" into three finite numbers.
core::Result<core::Vec3> parse_vec3(const std::string& text);

/// Runs the tool. Returns the process exit code; messages go to stderr, a
/// human summary to stdout unless JSON goes there.
int run_frontiers_tool(const FrontiersToolArgs& args);

}  // namespace sightline::tools
