# rtfgo::estimator - the smoother core. Deliberately links no transport, JSON
# or DDS library: everything here is math over the public types.
file(GLOB RTFGO_ESTIMATOR_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/math/*.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/factors/*.cc)
# rtfgo::types: Status and the enum names of the public headers (status.cc) -
# no Ceres, so the client library needs only this. PIC: linked into the shared
# client library.
list(REMOVE_ITEM RTFGO_ESTIMATOR_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/status.cc)
add_library(rtfgo_types STATIC status.cc)
add_library(rtfgo::types ALIAS rtfgo_types)
target_include_directories(rtfgo_types PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(rtfgo_types PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:rtfgo_warnings>)
set_target_properties(rtfgo_types PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(rtfgo_estimator ${RTFGO_ESTIMATOR_SOURCES})
add_library(rtfgo::estimator ALIAS rtfgo_estimator)
target_include_directories(rtfgo_estimator
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_estimator
  PUBLIC rtfgo::types Eigen3::Eigen
  PRIVATE Ceres::ceres PkgConfig::GEOGRAPHICLIB rtfgo_warnings)
