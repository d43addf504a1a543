find_package(benchmark REQUIRED)
file(GLOB RTFGO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(RTFGO_BENCH_SOURCES)
  add_executable(rtfgo-bench ${RTFGO_BENCH_SOURCES})
  target_include_directories(rtfgo-bench PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(rtfgo-bench PRIVATE RTFGO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(rtfgo-bench PRIVATE rtfgo::estimator rtfgo::io rtfgo::sim
    $<$<TARGET_EXISTS:rtfgo_replay>:rtfgo_replay> $<$<TARGET_EXISTS:rtfgo_server_core>:rtfgo_server_core>
    Ceres::ceres benchmark::benchmark benchmark::benchmark_main rtfgo_warnings)
endif()
