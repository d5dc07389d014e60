find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_executable(sightline-frontiers
  sightline_frontiers/main.cpp
  sightline_frontiers/frontiers_tool.cpp
)
target_link_libraries(sightline-frontiers PRIVATE
  sightline::core sightline::io CLI11::CLI11 nlohmann_json::nlohmann_json sightline_warnings)

# An agent's DDS side (AgentNode), shared by sightline-agent and
# sightline-sim run; and one robot's onboard process on a replay of
# recorded scans.
find_package(spdlog REQUIRED)
add_library(sightline_agent_node STATIC sightline_agent/agent_node.cpp
  sightline_agent/boot_counter.cpp)
target_include_directories(sightline_agent_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sightline_agent)
target_link_libraries(sightline_agent_node PUBLIC sightline::agent sightline::api
                      PRIVATE spdlog::spdlog sightline_warnings)
add_executable(sightline-agent
  sightline_agent/main.cpp
  sightline_agent/replay.cpp
)
target_link_libraries(sightline-agent PRIVATE
  sightline_agent_node sightline::io spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json
  sightline_warnings)

if(SIGHTLINE_WITH_SIM)
  add_executable(sightline-sim
    sightline_sim/coverage_feed.cpp
    sightline_sim/explore.cpp
    sightline_sim/main.cpp
    sightline_sim/sim_tool.cpp
  )
  target_link_libraries(sightline-sim PRIVATE
    sightline::sim sightline::agent sightline_agent_node sightline::io CLI11::CLI11
    nlohmann_json::nlohmann_json sightline_warnings)
endif()
