# The replay engine is a library so tests and benchmarks run it in-process.
add_library(rtfgo_replay replay/replay.cc)
add_library(rtfgo::replay ALIAS rtfgo_replay)
target_include_directories(rtfgo_replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_replay PUBLIC rtfgo::estimator rtfgo::io rtfgo::eval PRIVATE rtfgo_warnings)

add_executable(rtfgo-replay replay/main.cc)
target_link_libraries(rtfgo-replay PRIVATE rtfgo::replay nlohmann_json::nlohmann_json rtfgo_warnings)

# Plotting (gnuplot PNG) and the experiment runner (rtfgo-experiments).
add_subdirectory(plot)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/experiments/CMakeLists.txt)
  add_subdirectory(experiments)
endif()

# Allan deviation of a static IMU log -> the "imu_datasheet" noise figures.
add_executable(rtfgo-allan allan/main.cc)
target_link_libraries(rtfgo-allan PRIVATE rtfgo::eval rtfgo::io nlohmann_json::nlohmann_json rtfgo_warnings)
