# sightline::io: point cloud and mesh files. PCL stays inside src/pcl_io.cpp.
find_package(PCL 1.12 REQUIRED COMPONENTS common io)
find_package(BZip2 REQUIRED)

add_library(sightline_io
  src/file_io.cpp
  src/pcl_io.cpp
)
add_library(sightline::io ALIAS sightline_io)
target_include_directories(sightline_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(sightline_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(sightline_io PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(sightline_io
  PUBLIC sightline::core
  PRIVATE ${PCL_LIBRARIES} BZip2::BZip2 sightline_warnings)
