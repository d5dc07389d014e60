# sightline::agent: one robot's onboard autonomy. Depends on core only (DDS
# arrives with issue 5 through api/).
add_library(sightline_agent
  src/agent.cpp
)
add_library(sightline::agent ALIAS sightline_agent)
target_include_directories(sightline_agent PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(sightline_agent PUBLIC sightline::core PRIVATE sightline_warnings)
