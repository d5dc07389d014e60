find_package(GTest REQUIRED)
include(GoogleTest)

# One binary per module keeps link time low on two cores.
add_executable(sightline_core_tests
  core/frontier_scenes_test.cpp
)
target_link_libraries(sightline_core_tests PRIVATE sightline::core GTest::gtest_main sightline_warnings)
gtest_discover_tests(sightline_core_tests DISCOVERY_TIMEOUT 60)
