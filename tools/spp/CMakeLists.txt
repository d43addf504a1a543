# rtfgo-spp: our single-point solution of a RINEX observation file (rtfgo::gnss)
# written as RTKLIB .pos. The run is a library so the tests run it in-process.
add_library(rtfgo_spp_run spp_run.cc)
add_library(rtfgo::spp_run ALIAS rtfgo_spp_run)
target_include_directories(rtfgo_spp_run PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_spp_run PUBLIC rtfgo::gnss PRIVATE rtfgo::io rtfgo_warnings)

add_executable(rtfgo-spp main.cc)
target_link_libraries(rtfgo-spp PRIVATE rtfgo::spp_run rtfgo_warnings)
