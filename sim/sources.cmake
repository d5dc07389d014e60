set(SIGHTLINE_SIM_SOURCES
  src/comms.cpp
  src/ground_truth.cpp
  src/lidar.cpp
  src/mesh_io.cpp
  src/ray_caster.cpp
  src/worlds.cpp
)
