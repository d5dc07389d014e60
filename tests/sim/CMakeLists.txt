# sim tests: one binary for the module.
add_executable(sightline_sim_tests
  building_test.cpp
  comms_test.cpp
  ground_truth_test.cpp
  lidar_test.cpp
  mesh_io_test.cpp
  mine_test.cpp
  odometry_test.cpp
  ray_caster_test.cpp
  reachability_test.cpp
  terrain_test.cpp
  vehicle_test.cpp
  world_registry_test.cpp
  world_connectivity_test.cpp
  worlds_test.cpp
)
target_link_libraries(sightline_sim_tests PRIVATE sightline::sim GTest::gtest_main sightline_warnings)
# The real worlds, copied from ../shared/data into tests/data/worlds.
target_compile_definitions(sightline_sim_tests PRIVATE
  SIGHTLINE_WORLDS_DIR="${PROJECT_SOURCE_DIR}/tests/data/worlds")
gtest_discover_tests(sightline_sim_tests DISCOVERY_TIMEOUT 60)
