# rtfgo::gnss - GNSS measurement preparation from raw receiver data: RINEX
# observation / navigation readers, broadcast ephemeris, atmosphere models, the
# per-epoch SatelliteMeasurement list (the tightly coupled factors' input,
# satellite_measurement.h) and our own single-point solution. Depends on Eigen
# and rtfgo::common only, so the estimator may link it without a cycle.
file(GLOB RTFGO_GNSS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(rtfgo_gnss ${RTFGO_GNSS_SOURCES})
add_library(rtfgo::gnss ALIAS rtfgo_gnss)
target_include_directories(rtfgo_gnss PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(rtfgo_gnss PUBLIC rtfgo::common Eigen3::Eigen PRIVATE rtfgo_warnings)
