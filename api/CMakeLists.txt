# sightline::api: the DDS wire (issue 5). Topics, types and QoS of what
# agents and the base station exchange over Cyclone DDS, a small RAII layer
# over Cyclone's C API, validation of every received sample, and conversion
# to and from core's types. Depends on core; core knows nothing of DDS.
find_package(CycloneDDS REQUIRED)

set(SIGHTLINE_API_GEN_ROOT "${CMAKE_CURRENT_BINARY_DIR}/gen")
add_subdirectory(idl "${SIGHTLINE_API_GEN_ROOT}/sightline/msg")

add_library(sightline_api
  src/convert.cpp
  src/dds.cpp
  src/dds_config.cpp
  src/topics.cpp
  src/types.cpp
  src/validate.cpp
)
add_library(sightline::api ALIAS sightline_api)
target_include_directories(sightline_api PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(sightline_api
  PUBLIC sightline::core sightline_api_msg CycloneDDS::ddsc
  PRIVATE sightline_warnings)
# The loopback configuration every binary and test uses unless CYCLONEDDS_URI
# is set (dds_config.h).
target_compile_definitions(sightline_api PRIVATE
  SIGHTLINE_DDS_LOOPBACK_CONFIG="${PROJECT_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")
