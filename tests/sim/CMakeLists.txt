# sim tests: one binary for the module.
add_executable(sightline_sim_tests
  lidar_test.cpp
  odometry_test.cpp
  ray_caster_test.cpp
  reachability_test.cpp
  terrain_test.cpp
  vehicle_test.cpp
  worlds_test.cpp
)
target_link_libraries(sightline_sim_tests PRIVATE sightline::sim GTest::gtest_main sightline_warnings)
gtest_discover_tests(sightline_sim_tests DISCOVERY_TIMEOUT 60)
