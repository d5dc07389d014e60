# sim tests: one binary for the module.
add_executable(sightline_sim_tests
  building_test.cpp
  lidar_test.cpp
  mine_test.cpp
  ray_caster_test.cpp
  world_registry_test.cpp
  worlds_test.cpp
)
target_link_libraries(sightline_sim_tests PRIVATE sightline::sim GTest::gtest_main sightline_warnings)
gtest_discover_tests(sightline_sim_tests DISCOVERY_TIMEOUT 60)
