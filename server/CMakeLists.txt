# sightline::server: the base station. Issue 5: ingest of every DDS topic
# into one mission state and the mission database. Issue 6: global planning
# and the REST API over Boost.Beast (Beast only in http_server.cpp).
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # SHA-256 of the bearer token (token.h)

add_library(sightline_server
  src/assigner.cpp
  src/ingest_server.cpp
  src/mission_state.cpp
  src/team_planner.cpp
  src/json_codec.cpp
  src/rest_api.cpp
  src/stream_hub.cpp
  src/static_files.cpp
  src/token.cpp
  src/worker.cpp
  src/http_server.cpp
)
add_library(sightline::server ALIAS sightline_server)
target_include_directories(sightline_server PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(sightline_server
  PUBLIC sightline::core sightline::api sightline::storage
  PRIVATE spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json Boost::boost Threads::Threads OpenSSL::Crypto
          sightline_warnings)

add_executable(sightline-server src/main.cpp)
target_link_libraries(sightline-server PRIVATE
  sightline::server spdlog::spdlog CLI11::CLI11 sightline_warnings)
# The dashboard (web/) from the source tree unless --web-root says otherwise.
target_compile_definitions(sightline-server PRIVATE
  SIGHTLINE_DEFAULT_WEB_ROOT="${PROJECT_SOURCE_DIR}/web")
