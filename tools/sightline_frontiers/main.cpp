// sightline-frontiers: visibility and frontiers of one point cloud from one
// viewpoint (paper III-A). See README.md for usage.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>

#include "frontiers_tool.h"
#include "sightline/core/options_json.h"
#include "sightline/io/point_cloud_io.h"

int main(int argc, char** argv) {
  using namespace sightline;
  CLI::App app{"Visible mesh and 3D frontiers of a point cloud seen from one viewpoint"};
  app.set_version_flag("--version", "sightline-frontiers 0.1.0");
  std::string cloud;
  std::string viewpoint;
  std::string config;
  std::string kernel;
  std::optional<double> gamma;
  std::optional<double> radius;
  bool print_config = false;
  tools::FrontiersToolArgs args;
  app.add_option("--cloud", cloud, "Point cloud: .pcd, .ply, text 'x y z' per line, or .bz2 text")
      ->required();
  app.add_option("--viewpoint", viewpoint, "Sensor position X,Y,Z in metres")->required();
  app.add_option("--config", config, "JSON options file (unknown keys are rejected)");
  app.add_option("--kernel", kernel, "Visibility kernel: exponential (paper eq. 3) or spherical")
      ->check(CLI::IsMember({"exponential", "spherical"}));
  app.add_option("--gamma", gamma, "Exponent of the exponential kernel, in [-1, 0)");
  app.add_option("--radius", radius, "Radius R of the spherical-flip kernel, metres");
  app.add_flag("--visibility-only", args.visibility_only,
               "Only the visibility of exactly the given points: no voxels, sphere or frontiers");
  app.add_option("--json", args.json_path,
                 "Write the result as JSON to this file, or - for stdout");
  app.add_option("--mesh", args.mesh_path, "Write the visible mesh as a binary PLY file");
  app.add_flag("--print-config", print_config, "Print the effective options as JSON and exit");
  CLI11_PARSE(app, argc, argv);

  auto fail = [](const std::string& m) {
    std::fprintf(stderr, "sightline-frontiers: error: %s\n", m.c_str());
    return 2;
  };
  if (!config.empty()) {
    auto text = io::read_file(config, 16u << 20);
    if (!text) return fail("--config: " + text.error().message);
    auto parsed = core::parse_pipeline_options(*text);
    if (!parsed) return fail("--config " + config + ": " + parsed.error().message);
    args.options = *parsed;
  }
  if (!kernel.empty()) args.options.visibility.kernel = *core::parse_kernel(kernel);
  if (gamma) args.options.visibility.gamma = *gamma;
  if (radius) {
    if (!(*radius > 0.0)) return fail("--radius must be a positive number of metres");
    args.options.visibility.flip_radius_m = *radius;
  }
  if (auto st = core::validate(args.options); !st) return fail(st.error().message);
  if (print_config) {
    std::printf("%s\n", core::to_json(args.options).c_str());
    return 0;
  }
  auto vp = tools::parse_vec3(viewpoint);
  if (!vp) return fail("--viewpoint: " + vp.error().message);
  args.cloud_path = cloud;
  args.viewpoint = *vp;
  return tools::run_frontiers_tool(args);
}
