# sightline::core: the paper's algorithms. Pure: no I/O, no threads, no clocks.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Qhull REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_library(sightline_core
  src/assignment.cpp
  src/frontier_discount.cpp
  src/frontier_mesh.cpp
  src/flight_planner.cpp
  src/frontier_pipeline.cpp
  src/frontier_selection.cpp
  src/frontier_tracker.cpp
  src/geometry.cpp
  src/observer_planning.cpp
  src/options_json.cpp
  src/point_set.cpp
  src/range_sphere.cpp
  src/segmentation.cpp
  src/star_mesh_index.cpp
  src/traversability_map.cpp
  src/surface_index.cpp
  src/topometric_map.cpp
  src/trajectory.cpp
  src/update_scheduler.cpp
  src/visibility.cpp
  src/voxel_cache.cpp
)
add_library(sightline::core ALIAS sightline_core)
target_include_directories(sightline_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(sightline_core
  PUBLIC Eigen3::Eigen
  PRIVATE Qhull::qhull_r nlohmann_json::nlohmann_json sightline_warnings)
