#pragma once

// JSON form of the pipeline options. A document may give any subset of the
// keys (the rest keep their defaults); an unknown key, a value of the wrong
// type or a value out of range is an error whose message names the key path,
// e.g. "segmentation.min_area_m2: expected a number, got string".
//
//   {
//     "voxel_cache":   {"voxel_size_m": 0.3, "max_voxels": 4000000},
//     "point_set":     {"max_range_m": 9, "subsample_range_m": 1.5, "min_range_m": 0.05,
//                       "min_points_for_normal": 3, "exclude_back_facing": true},
//     "range_sphere":  {"angular_spacing_deg": 4, "min_elevation_deg": -90, ...},
//     "visibility":    {"kernel": "exponential", "gamma": -0.018, "flip_radius_m": 0,
//                       "flip_radius_factor": 100, "qhull_options": "Qt Q0 Q3 Q5 Q8", ...},
//     "discontinuity": {"long_edge_m": 0.8, "max_levels": 1},
//     "segmentation":  {"diameter_limit_m": 4.5, "min_area_m2": 0.2,
//                       "grow_through_shared_vertex": true}
//   }

#include <string>
#include <string_view>

#include "sightline/core/frontier_pipeline.h"
#include "sightline/core/result.h"

namespace sightline::core {

/// Parses a JSON document into options, starting from `base` (defaults if
/// omitted), and validates the result.
Result<FrontierPipelineOptions> parse_pipeline_options(std::string_view json_text,
                                                       const FrontierPipelineOptions& base = {});

/// The full options as a JSON document (every key), two-space indented.
std::string to_json(const FrontierPipelineOptions& options);

/// Parses a kernel name: "exponential" or "spherical".
Result<VisibilityKernel> parse_kernel(std::string_view name);

}  // namespace sightline::core
