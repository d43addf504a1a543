# rtfgo::plot: figures as PNG through gnuplot (Debian gnuplot-nox). Included
# from tools/CMakeLists.txt; used by rtfgo-experiments and rtfgo-stream --plot.
add_library(rtfgo_plot plot.cc error_vs_sigma.cc)
add_library(rtfgo::plot ALIAS rtfgo_plot)
target_include_directories(rtfgo_plot PUBLIC ${PROJECT_SOURCE_DIR})
# Status (rtfgo/status.h) lives in the core.
target_link_libraries(rtfgo_plot PUBLIC rtfgo::estimator PRIVATE rtfgo_warnings)
