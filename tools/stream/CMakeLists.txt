# rtfgo-stream: streams a dataset folder to rtfgo-server through rtfgo::client.
# Included from client/CMakeLists.txt (after tools/, so rtfgo::plot exists).
# The engine is a library so the tests run it in-process.
add_library(rtfgo_stream stream.cc truth_track.cc outputs.cc progress.cc plots.cc args.cc)
add_library(rtfgo::stream ALIAS rtfgo_stream)
target_include_directories(rtfgo_stream PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_stream
  PUBLIC rtfgo::client rtfgo::estimator rtfgo::io rtfgo::eval rtfgo::plot
  PRIVATE nlohmann_json::nlohmann_json rtfgo_warnings)
# --dds loads the client's DDS plugin: build it with every program of this library.
add_dependencies(rtfgo_stream rtfgo_client_dds)

add_executable(rtfgo-stream main.cc)
target_link_libraries(rtfgo-stream PRIVATE rtfgo::stream rtfgo::metrics_json nlohmann_json::nlohmann_json rtfgo_warnings)
