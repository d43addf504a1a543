# rtfgo_client (rtfgo::client): the C++ client of rtfgo-server over HTTP and
# DDS (issue 4). A SHARED library: its private dependencies (cpp-httplib,
# Cyclone DDS, nlohmann_json, rtfgo::common, rtfgo::dds_wire) stay inside it, so
# the installed package needs only Eigen (the public value types). The public
# headers (rtfgo/client.h, rtfgo/buffered_sender.h) pull in no httplib / JSON /
# Ceres / DDS header.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(rtfgo_client SHARED client.cc http_transport.cc dds_transport.cc dds_exchange.cc dds_reader.cc
  buffered_sender.cc wire.cc)
add_library(rtfgo::client ALIAS rtfgo_client)
set_target_properties(rtfgo_client PROPERTIES EXPORT_NAME client
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(rtfgo_client
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR})
# rtfgo::common's objects are linked in whole: Status::toString & co. are the
# client's API too.
target_link_libraries(rtfgo_client
  PUBLIC Eigen3::Eigen
  PRIVATE rtfgo::common rtfgo::dds_wire nlohmann_json::nlohmann_json PkgConfig::HTTPLIB Threads::Threads rtfgo_warnings)
add_dependencies(rtfgo_client rtfgo_dds_idl_generate)

# The README's example, compiled so it cannot rot (links rtfgo::client only).
add_executable(rtfgo-client-example example.cc)
target_link_libraries(rtfgo-client-example PRIVATE rtfgo::client rtfgo_warnings)

# cmake --install: library, public headers, exported package (find_package(rtfgo)
# -> rtfgo::client). Component rtfgo_client (tests/client_install_test.cc).
install(TARGETS rtfgo_client EXPORT rtfgoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT rtfgo_client
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT rtfgo_client
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT rtfgo_client)
install(FILES
  ${PROJECT_SOURCE_DIR}/include/rtfgo/client.h ${PROJECT_SOURCE_DIR}/include/rtfgo/buffered_sender.h
  ${PROJECT_SOURCE_DIR}/include/rtfgo/status.h ${PROJECT_SOURCE_DIR}/include/rtfgo/time.h
  ${PROJECT_SOURCE_DIR}/include/rtfgo/types.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rtfgo COMPONENT rtfgo_client)
install(EXPORT rtfgoTargets NAMESPACE rtfgo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtfgo COMPONENT rtfgo_client)
configure_package_config_file(rtfgoConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtfgo)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtfgo COMPONENT rtfgo_client)

# rtfgo-stream (tools/stream): dataset streaming over the client.
add_subdirectory(${PROJECT_SOURCE_DIR}/tools/stream ${CMAKE_CURRENT_BINARY_DIR}/stream)
