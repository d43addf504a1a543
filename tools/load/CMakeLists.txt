# rtfgo-load (issue 4): the load tester. Added after server/ (it spawns the
# server in-process); needs the simulator (rtfgo::sim) and the DDS wire layer
# (rtfgo::dds_wire).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)

add_library(rtfgo_load workload.cc http_load.cc dds_load.cc load.cc report.cc ramp.cc overhead.cc)
add_library(rtfgo::load ALIAS rtfgo_load)
target_include_directories(rtfgo_load PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_load
  PUBLIC rtfgo::server rtfgo::dds_wire rtfgo::sim rtfgo::io nlohmann_json::nlohmann_json PkgConfig::HTTPLIB
         Threads::Threads
  PRIVATE rtfgo_warnings)

add_executable(rtfgo-load main.cc)
target_link_libraries(rtfgo-load PRIVATE rtfgo::load rtfgo::netns rtfgo_warnings)

# tests/load_*_test.cc run the rtfgo-load executable: build it with them
# (the test targets are defined later, in tests/; hence the deferred call).
function(rtfgo_load_test_dependencies)
  file(GLOB tests ${PROJECT_SOURCE_DIR}/tests/load_*_test.cc)
  foreach(src ${tests})
    get_filename_component(name ${src} NAME_WE)
    if(TARGET ${name})
      add_dependencies(${name} rtfgo-load)
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL rtfgo_load_test_dependencies)
