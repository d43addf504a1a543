# rtfgo::sim - trajectory / IMU / GNSS simulator with known truth: the tests,
# the benchmarks and rtfgo-load's simulated vehicles. Over the core's public
# types only.
file(GLOB RTFGO_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(rtfgo_sim ${RTFGO_SIM_SOURCES})
add_library(rtfgo::sim ALIAS rtfgo_sim)
target_include_directories(rtfgo_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_sim PUBLIC rtfgo::estimator PRIVATE rtfgo_warnings)
