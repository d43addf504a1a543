# libFuzzer targets (RTFGO_FUZZ=ON, clang): one executable per parser,
# fuzz_<name>, with its seed corpus in corpus/<name>/; .ci/fuzz runs each for a
# bounded time. The code under test is instrumented through rtfgo_warnings
# (top-level CMakeLists.txt); -fsanitize=fuzzer here adds libFuzzer's main.
set(RTFGO_FUZZ_TARGETS nmea rtklib_pos imu_csv config_json json_codec rinex)

add_custom_target(rtfgo-fuzz)
foreach(name ${RTFGO_FUZZ_TARGETS})
  add_executable(fuzz_${name} fuzz_${name}.cc)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR})
  # The RINEX readers (rtfgo::gnss) need no io / estimator build.
  if(name STREQUAL "rinex")
    target_link_libraries(fuzz_${name} PRIVATE rtfgo::gnss rtfgo_warnings)
  else()
    target_link_libraries(fuzz_${name} PRIVATE rtfgo::io rtfgo_warnings)
  endif()
  if(name STREQUAL "json_codec")
    target_link_libraries(fuzz_${name} PRIVATE rtfgo::server)
  endif()
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(rtfgo-fuzz fuzz_${name})
endforeach()
