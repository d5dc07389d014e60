set(SIGHTLINE_SIM_SOURCES
  src/building.cpp
  src/lidar.cpp
  src/mine.cpp
  src/ray_caster.cpp
  src/world_registry.cpp
  src/worlds.cpp
)
