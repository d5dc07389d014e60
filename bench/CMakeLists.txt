# Benchmarks: harnesses that print figures (see docs/benchmarks.md).
find_package(octomap REQUIRED)
find_package(CLI11 REQUIRED)

if(SIGHTLINE_WITH_SIM)
  add_executable(sightline-bench-frontiers frontier_bench.cpp)
  target_include_directories(sightline-bench-frontiers SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
  target_link_libraries(sightline-bench-frontiers PRIVATE
    sightline::core sightline::sim ${OCTOMAP_LIBRARIES} CLI11::CLI11 sightline_warnings)
endif()
