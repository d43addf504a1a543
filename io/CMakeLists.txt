# rtfgo::io - dataset/file formats (CSV, RTKLIB .pos, NMEA, dataset.json) and
# JSON config parsing. Depends on the core's public types, never the reverse.
file(GLOB RTFGO_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(rtfgo_io ${RTFGO_IO_SOURCES})
add_library(rtfgo::io ALIAS rtfgo_io)
target_include_directories(rtfgo_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_io
  PUBLIC rtfgo::estimator
  PRIVATE nlohmann_json::nlohmann_json PkgConfig::GEOGRAPHICLIB rtfgo_warnings)
