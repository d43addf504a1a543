# The network sandbox of the test programs (tools/common/netns.h): the DDS tests
# and rtfgo-load; no shipped library links it.
add_library(rtfgo_netns common/netns.cc)
add_library(rtfgo::netns ALIAS rtfgo_netns)
target_include_directories(rtfgo_netns PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_netns PRIVATE rtfgo_warnings)

# The replay engine is a library so tests and benchmarks run it in-process.
add_library(rtfgo_replay replay/replay.cc)
add_library(rtfgo::replay ALIAS rtfgo_replay)
target_include_directories(rtfgo_replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_replay PUBLIC rtfgo::estimator rtfgo::io rtfgo::eval rtfgo::gnss PRIVATE rtfgo_warnings)

add_executable(rtfgo-replay replay/main.cc)
target_link_libraries(rtfgo-replay PRIVATE rtfgo::replay nlohmann_json::nlohmann_json rtfgo_warnings)

# Plotting (gnuplot PNG) and the experiment runner (rtfgo-experiments).
add_subdirectory(plot)
add_subdirectory(experiments)

# Allan deviation of a static IMU log -> the "imu_datasheet" noise figures.
add_executable(rtfgo-allan allan/main.cc)
target_link_libraries(rtfgo-allan PRIVATE rtfgo::eval rtfgo::io nlohmann_json::nlohmann_json rtfgo_warnings)

# Single-point solution of RINEX raw observations (rtfgo-spp).
add_subdirectory(spp)
