# rtfgo::eval - accuracy metrics against truth (the BASELINES.md method).
file(GLOB RTFGO_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(rtfgo_eval ${RTFGO_EVAL_SOURCES})
add_library(rtfgo::eval ALIAS rtfgo_eval)
target_include_directories(rtfgo_eval PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_eval
  PUBLIC rtfgo::io
  PRIVATE PkgConfig::GEOGRAPHICLIB rtfgo_warnings)
