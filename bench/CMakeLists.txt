# Benchmarks: harnesses that print figures (see docs/benchmarks.md).
find_package(CLI11 REQUIRED)

if(SIGHTLINE_WITH_SIM)
  add_executable(sightline-bench-frontiers frontier_bench.cpp)
  # The OctoMap path is the agent's dense baseline (OctomapFrontierMap).
  target_link_libraries(sightline-bench-frontiers PRIVATE
    sightline::core sightline::agent sightline::sim CLI11::CLI11 sightline_warnings)

  add_executable(sightline-bench-ground ground_bench.cpp)
  target_link_libraries(sightline-bench-ground PRIVATE
    sightline::core sightline::sim CLI11::CLI11 sightline_warnings)

  add_executable(sightline-bench-raycast raycast_bench.cpp)
  target_link_libraries(sightline-bench-raycast PRIVATE sightline::sim CLI11::CLI11 sightline_warnings)
  target_compile_definitions(sightline-bench-raycast PRIVATE
    SIGHTLINE_GARAGE_DAE="${PROJECT_SOURCE_DIR}/tests/data/worlds/parking_garage.dae")
endif()

add_executable(sightline-bench-storage storage_bench.cpp)
target_link_libraries(sightline-bench-storage PRIVATE sightline::storage CLI11::CLI11 sightline_warnings)

add_executable(sightline-bench-ingest ingest_bench.cpp)
target_link_libraries(sightline-bench-ingest PRIVATE
  sightline::server sightline::api CLI11::CLI11 sightline_warnings)

add_executable(sightline-bench-planning planning_bench.cpp)
target_link_libraries(sightline-bench-planning PRIVATE
  sightline::server CLI11::CLI11 sightline_warnings)

add_executable(sightline-bench-rest rest_bench.cpp)
target_link_libraries(sightline-bench-rest PRIVATE
  sightline::server CLI11::CLI11 sightline_warnings)

# Keep the harness from rotting: a short run as a test (no timing is asserted).
if(SIGHTLINE_BUILD_TESTS)
  add_test(NAME bench_storage_smoke
           COMMAND sightline-bench-storage --frontiers 2000 --unbatched 200 --commands 5)
  add_test(NAME bench_planning_smoke
           COMMAND sightline-bench-planning --nodes 2000 --queries 20 --agents 4 --frontiers 50
                   --repeats 2)
  add_test(NAME bench_ingest_smoke
           COMMAND sightline-bench-ingest --duration 2 --rate 2000 --frontiers-per-agent 100)
endif()
if(SIGHTLINE_WITH_SIM AND SIGHTLINE_BUILD_TESTS)
  add_test(NAME bench_frontiers_smoke COMMAND sightline-bench-frontiers --scans 40)
  add_test(NAME bench_raycast_smoke COMMAND sightline-bench-raycast --scans 2)
  add_test(NAME bench_ground_smoke COMMAND sightline-bench-ground --max-scans 60)
endif()
