find_package(benchmark REQUIRED)
file(GLOB RTFGO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(rtfgo-bench ${RTFGO_BENCH_SOURCES})
target_include_directories(rtfgo-bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(rtfgo-bench PRIVATE RTFGO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(rtfgo-bench PRIVATE rtfgo::estimator rtfgo::io rtfgo::sim rtfgo::replay rtfgo::server
  Ceres::ceres benchmark::benchmark benchmark::benchmark_main rtfgo_warnings)
