# rtfgo-experiments: the analysis of issue 5 (accuracy table, A(theta), tau / lag /
# propagation sweeps, ablations) over rtfgo::replay, with figures via rtfgo::plot.
# The engine is a library so tests/experiments_test.cc runs it in-process.
add_library(rtfgo_experiments suite.cc table.cc runs.cc integrity.cc analyses_accuracy.cc analyses_sweeps.cc
  experiments.cc summary.cc)
add_library(rtfgo::experiments ALIAS rtfgo_experiments)
target_include_directories(rtfgo_experiments PUBLIC ${PROJECT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(rtfgo_experiments PUBLIC rtfgo::replay rtfgo::plot nlohmann_json::nlohmann_json
  PRIVATE Threads::Threads rtfgo_warnings)

add_executable(rtfgo-experiments main.cc)
target_link_libraries(rtfgo-experiments PRIVATE rtfgo::experiments rtfgo_warnings)
