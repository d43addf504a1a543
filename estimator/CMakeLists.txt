# rtfgo::estimator - the smoother core. Deliberately links no transport, JSON
# or DDS library: everything here is math over the public types.
file(GLOB RTFGO_ESTIMATOR_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/math/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/factors/*.cc)
# rtfgo::common: what the core and the client library both define - Status and
# the names of the public headers' enums (status.cc), EstimatorOptions'
# validate() / toString() and its field table (options.cc, options_registry.cc);
# no Ceres, JSON or DDS. An OBJECT library: its objects go into each target that
# links it directly (rtfgo_estimator; the shared rtfgo_client, whose API they
# are too), so they are compiled once. PIC for the shared client library.
set(RTFGO_COMMON_SOURCES status.cc options.cc options_registry.cc)
foreach(src ${RTFGO_COMMON_SOURCES})
  list(REMOVE_ITEM RTFGO_ESTIMATOR_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${src})
endforeach()
add_library(rtfgo_common OBJECT ${RTFGO_COMMON_SOURCES})
add_library(rtfgo::common ALIAS rtfgo_common)
target_include_directories(rtfgo_common PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(rtfgo_common PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:rtfgo_warnings>)
set_target_properties(rtfgo_common PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(rtfgo_estimator ${RTFGO_ESTIMATOR_SOURCES})
add_library(rtfgo::estimator ALIAS rtfgo_estimator)
target_include_directories(rtfgo_estimator
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_estimator
  PUBLIC rtfgo::common Eigen3::Eigen
  PRIVATE Ceres::ceres PkgConfig::GEOGRAPHICLIB rtfgo_warnings)
