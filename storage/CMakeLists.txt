# sightline::storage: the base station's SQLite memory of a mission (one file
# per mission, WAL). SQLite stays inside src/; no public header includes it.
find_package(SQLite3 3.35 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

add_library(sightline_storage
  src/mission_store.cpp
  src/records.cpp
  src/row_codec.cpp
  src/schema.cpp
  src/sqlite.cpp
  src/store_reader.cpp
  src/store_writer.cpp
  src/validation.cpp
  src/write_batch.cpp
)
add_library(sightline::storage ALIAS sightline_storage)
target_include_directories(sightline_storage PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(sightline_storage
  PUBLIC sightline::core Threads::Threads
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json sightline_warnings)
