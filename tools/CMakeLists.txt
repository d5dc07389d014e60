find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_executable(sightline-frontiers
  sightline_frontiers/main.cpp
  sightline_frontiers/frontiers_tool.cpp
)
target_link_libraries(sightline-frontiers PRIVATE
  sightline::core sightline::io CLI11::CLI11 nlohmann_json::nlohmann_json sightline_warnings)

if(SIGHTLINE_WITH_SIM)
  add_executable(sightline-sim
    sightline_sim/explore.cpp
    sightline_sim/main.cpp
    sightline_sim/sim_tool.cpp
  )
  target_link_libraries(sightline-sim PRIVATE
    sightline::sim sightline::agent sightline::io CLI11::CLI11 nlohmann_json::nlohmann_json
    sightline_warnings)
endif()

# One robot's onboard process on a replay of recorded scans, over DDS.
find_package(spdlog REQUIRED)
add_executable(sightline-agent
  sightline_agent/agent_node.cpp
  sightline_agent/main.cpp
  sightline_agent/replay.cpp
)
target_link_libraries(sightline-agent PRIVATE
  sightline::agent sightline::api sightline::io spdlog::spdlog CLI11::CLI11 sightline_warnings)
