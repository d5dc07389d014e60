find_package(GTest REQUIRED)
include(GoogleTest)

# Under sanitizers, test sources compile without UBSan's vptr check, and the
# suites whose time is in compiling (not computing: JSON, HTTP, DDS, SQLite
# round trips) at -O0: rest_test.cpp 67 s -> 27 s. The core, sim and agent
# suites keep -O1 (their brute-force checks run 3-9x slower at -O0); the
# libraries keep -O1 and every check.
if(SIGHTLINE_SANITIZE MATCHES "undefined")
  add_compile_options(-fno-sanitize=vptr)
endif()
function(sightline_compile_light target)
  if(SIGHTLINE_SANITIZE)
    target_compile_options(${target} PRIVATE -O0)
  endif()
endfunction()

# One binary per module keeps link time low on two cores.
add_executable(sightline_core_tests
  core/assignment_test.cpp
  core/flight_planner_test.cpp
  core/floor_test.cpp
  core/frontier_discount_test.cpp
  core/frontier_mesh_test.cpp
  core/frontier_scenes_test.cpp
  core/frontier_selection_test.cpp
  core/frontier_tracker_test.cpp
  core/geometry_test.cpp
  core/observer_planning_test.cpp
  core/options_json_test.cpp
  core/point_set_test.cpp
  core/range_sphere_test.cpp
  core/star_mesh_index_test.cpp
  core/topometric_map_test.cpp
  core/trajectory_test.cpp
  core/update_scheduler_test.cpp
  core/visibility_test.cpp
  core/traversability_map_test.cpp
  core/voxel_cache_test.cpp
)
target_link_libraries(sightline_core_tests PRIVATE sightline::core GTest::gtest_main sightline_warnings)
target_compile_definitions(sightline_core_tests PRIVATE
  SIGHTLINE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/deploy/config")
gtest_discover_tests(sightline_core_tests DISCOVERY_TIMEOUT 60)

# The DDS wire. Every test runs on its own domain and partition over the
# loopback configuration (tests/api/dds_test_support.h); ctest runs them in
# parallel without crossing.
add_executable(sightline_api_tests
  api/convert_test.cpp
  api/cross_process_test.cpp
  api/dds_semantics_test.cpp
  api/dds_test_support.cpp
  api/topics_test.cpp
  api/validation_test.cpp
  api/wire_roundtrip_test.cpp
)
sightline_compile_light(sightline_api_tests)
target_link_libraries(sightline_api_tests PRIVATE sightline::api GTest::gtest_main sightline_warnings)
gtest_discover_tests(sightline_api_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)

if(SIGHTLINE_WITH_SIM)
  add_subdirectory(sim)
endif()

find_package(nlohmann_json 3.10 REQUIRED)
find_package(BZip2 REQUIRED)
# io and the command-line tools (the tools are run as a user runs them).
add_executable(sightline_tool_tests
  io/point_cloud_io_test.cpp
  tools/frontiers_tool_test.cpp
  $<$<BOOL:${SIGHTLINE_WITH_SIM}>:tools/sim_tool_test.cpp>
)
sightline_compile_light(sightline_tool_tests)
target_link_libraries(sightline_tool_tests PRIVATE
  sightline::io nlohmann_json::nlohmann_json BZip2::BZip2 GTest::gtest_main sightline_warnings)
add_dependencies(sightline_tool_tests sightline-frontiers)
if(SIGHTLINE_WITH_SIM)
  add_dependencies(sightline_tool_tests sightline-sim)
  target_compile_definitions(sightline_tool_tests PRIVATE
    SIGHTLINE_SIM_BIN="$<TARGET_FILE:sightline-sim>")
endif()
target_compile_definitions(sightline_tool_tests PRIVATE
  SIGHTLINE_FRONTIERS_BIN="$<TARGET_FILE:sightline-frontiers>"
  SIGHTLINE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  SIGHTLINE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/deploy/config")
gtest_discover_tests(sightline_tool_tests DISCOVERY_TIMEOUT 60)

# The agent module: onboard autonomy and the OctoMap baseline.
add_executable(sightline_agent_tests
  agent/agent_test.cpp
  agent/octomap_frontiers_test.cpp
)
target_link_libraries(sightline_agent_tests PRIVATE sightline::agent GTest::gtest_main sightline_warnings)
gtest_discover_tests(sightline_agent_tests DISCOVERY_TIMEOUT 60)

# storage: the mission database through real SQLite files (the tests also
# open the files with SQLite directly, to make old or damaged ones).
find_package(SQLite3 3.35 REQUIRED)
add_executable(sightline_storage_tests
  storage/bad_input_test.cpp
  storage/crash_durability_test.cpp
  storage/mission_store_test.cpp
  storage/schema_migration_test.cpp
)
sightline_compile_light(sightline_storage_tests)
target_link_libraries(sightline_storage_tests PRIVATE
  sightline::storage SQLite::SQLite3 GTest::gtest_main sightline_warnings)
gtest_discover_tests(sightline_storage_tests DISCOVERY_TIMEOUT 60)

# server: ingest in process (IngestServer) and the built sightline-server and
# sightline-agent as child processes, each test on its own DDS domain and
# partition over loopback (tests/api/dds_test_support.h).
add_executable(sightline_server_tests
  api/dds_test_support.cpp
  server/agent_node_test.cpp
  server/agent_process_test.cpp
  server/assigner_test.cpp
  server/ingest_test.cpp
  server/mission_folder_test.cpp
  server/server_process_test.cpp
  server/http_client.cpp
  server/rest_test.cpp
  server/static_files_test.cpp
  server/stream_test.cpp
  server/team_planner_test.cpp
  $<$<BOOL:${SIGHTLINE_WITH_SIM}>:server/sim_run_test.cpp>
)
sightline_compile_light(sightline_server_tests)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
target_link_libraries(sightline_server_tests PRIVATE
  sightline::server sightline::io sightline_agent_node Boost::boost nlohmann_json::nlohmann_json
  GTest::gtest_main sightline_warnings)
add_dependencies(sightline_server_tests sightline-server sightline-agent)
target_compile_definitions(sightline_server_tests PRIVATE
  SIGHTLINE_SERVER_BIN="$<TARGET_FILE:sightline-server>"
  SIGHTLINE_AGENT_BIN="$<TARGET_FILE:sightline-agent>")
if(SIGHTLINE_WITH_SIM)
  add_dependencies(sightline_server_tests sightline-sim)
  target_compile_definitions(sightline_server_tests PRIVATE
    SIGHTLINE_SIM_BIN="$<TARGET_FILE:sightline-sim>")
endif()
gtest_discover_tests(sightline_server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The dashboard in a real browser (issue 7): node's test runner, playwright-core
# (web/node_modules) driving Debian's chromium against sightline-server and a
# short `sightline-sim run` mission. Screenshots go to test-artifacts/dashboard.
# Needs what deploy/install-deps.sh installs (node, chromium, npm ci in web/):
# without them the test fails and says so.
if(SIGHTLINE_WITH_SIM)
  find_program(SIGHTLINE_NODE node REQUIRED)
  add_test(NAME Dashboard.InChromium
    COMMAND ${SIGHTLINE_NODE} --test --test-reporter=spec
            ${CMAKE_CURRENT_SOURCE_DIR}/web/dashboard.test.mjs)
  set_tests_properties(Dashboard.InChromium PROPERTIES
    TIMEOUT 420
    ENVIRONMENT
      "SIGHTLINE_SERVER_BIN=$<TARGET_FILE:sightline-server>;SIGHTLINE_SIM_BIN=$<TARGET_FILE:sightline-sim>;SIGHTLINE_WEB_ROOT=${PROJECT_SOURCE_DIR}/web;SIGHTLINE_ARTIFACTS=${CMAKE_BINARY_DIR}/test-artifacts/dashboard;SIGHTLINE_SANITIZED=${SIGHTLINE_SANITIZE}")
endif()
