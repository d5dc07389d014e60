# sightline::agent: one robot's onboard autonomy. Depends on core (DDS
# arrives with issue 5 through api/). OctoMap serves the dense baseline only.
find_package(octomap REQUIRED)
add_library(sightline_agent
  src/agent.cpp
  src/octomap_frontiers.cpp
)
add_library(sightline::agent ALIAS sightline_agent)
target_include_directories(sightline_agent PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(sightline_agent SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(sightline_agent PUBLIC sightline::core
                      PRIVATE ${OCTOMAP_LIBRARIES} sightline_warnings)
