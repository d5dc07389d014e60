# sightline::sim: worlds, LiDAR and ray casting (written by the sim work; see docs/architecture.md).
# Embree stays inside src/ray_caster.cpp: no Embree type appears in a public header.
find_package(embree 3 REQUIRED)
# assimp stays inside src/mesh_io.cpp likewise.
find_package(assimp REQUIRED)

# Sources are listed in sources.cmake, one line per file.
include(${CMAKE_CURRENT_SOURCE_DIR}/sources.cmake)
add_library(sightline_sim ${SIGHTLINE_SIM_SOURCES})
add_library(sightline::sim ALIAS sightline_sim)
target_include_directories(sightline_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(sightline_sim
  PUBLIC sightline::core
  PRIVATE embree assimp::assimp sightline_warnings)
