# sightline::sim: worlds, LiDAR and ray casting (written by the sim work; see docs/architecture.md).
# Embree stays inside src/ray_caster.cpp: no Embree type appears in a public header.
find_package(embree 3 REQUIRED)

add_library(sightline_sim
  src/lidar.cpp
  src/ray_caster.cpp
  src/worlds.cpp
)
add_library(sightline::sim ALIAS sightline_sim)
target_include_directories(sightline_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(sightline_sim
  PUBLIC sightline::core
  PRIVATE embree sightline_warnings)
