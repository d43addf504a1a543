# rtfgo_client (rtfgo::client): the C++ client of rtfgo-server over HTTP and
# DDS (issue 4). SHARED libraries: their private dependencies (cpp-httplib,
# Cyclone DDS, nlohmann_json, rtfgo::common, rtfgo::dds_wire) stay inside them,
# so the installed package needs only Eigen (the public value types) to build
# against. The public headers (include/rtfgo/) pull in no httplib / JSON /
# Ceres / DDS header. Three libraries, so that an HTTP-only program loads no DDS:
#   librtfgo_client.so            HTTP transport, the Client, BufferedSender, Status,
#                                 EstimatorOptions (validate, toString)
#   rtfgo/librtfgo_client_dds.so  the DDS transport, a plugin dlopen()ed by the first
#                                 "dds://" client (client/dds_loader.cc)
#   librtfgo_client_io.so         rtfgo::io: the IMU CSV / RTKLIB .pos / NMEA readers
#                                 and EstimatorOptions <-> JSON (include/rtfgo/io/)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(rtfgo_client SHARED client.cc http_transport.cc dds_loader.cc buffered_sender.cc wire.cc)
add_library(rtfgo::client ALIAS rtfgo_client)
set_target_properties(rtfgo_client PROPERTIES EXPORT_NAME client
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} INSTALL_RPATH "$ORIGIN")
target_include_directories(rtfgo_client
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR})
# rtfgo::common's objects are linked in whole: Status::toString, EstimatorOptions::validate
# & co. are the client's API too.
target_link_libraries(rtfgo_client
  PUBLIC Eigen3::Eigen
  PRIVATE rtfgo::common nlohmann_json::nlohmann_json PkgConfig::HTTPLIB Threads::Threads ${CMAKE_DL_LIBS}
    rtfgo_warnings)

# The DDS plugin: a MODULE (loaded, never linked), in rtfgo/ beside the client
# library in the build tree as in an install. Its programs must have it built.
add_library(rtfgo_client_dds MODULE dds_transport.cc dds_exchange.cc dds_reader.cc)
set_target_properties(rtfgo_client_dds PROPERTIES OUTPUT_NAME rtfgo_client_dds
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/rtfgo INSTALL_RPATH "$ORIGIN/..")
target_include_directories(rtfgo_client_dds PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_client_dds PRIVATE rtfgo_client rtfgo::dds_wire Threads::Threads rtfgo_warnings)
add_dependencies(rtfgo_client_dds rtfgo_dds_idl_generate)

# rtfgo::io of the installed package (in the tree, rtfgo::io is the static io/
# library, which holds the same objects).
add_library(rtfgo_client_io SHARED)
set_target_properties(rtfgo_client_io PROPERTIES EXPORT_NAME io
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} INSTALL_RPATH "$ORIGIN")
target_include_directories(rtfgo_client_io
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(rtfgo_client_io PUBLIC rtfgo_client PRIVATE rtfgo_io_formats nlohmann_json::nlohmann_json
  rtfgo_warnings)

# The README's example, compiled so it cannot rot (links rtfgo::client only).
add_executable(rtfgo-client-example example.cc)
target_link_libraries(rtfgo-client-example PRIVATE rtfgo::client rtfgo_warnings)

# cmake --install / CPack (cmake/packaging.cmake): components
#   client      the shared libraries (Debian librtfgo-client)
#   client_dds  the DDS plugin (librtfgo-client-dds)
#   client_dev  headers, the .so links, the CMake package find_package(rtfgo) ->
#               rtfgo::client, rtfgo::io (librtfgo-client-dev)
install(TARGETS rtfgo_client rtfgo_client_io EXPORT rtfgoTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT client NAMELINK_COMPONENT client_dev
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT client_dev
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT client)
install(TARGETS rtfgo_client_dds LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/rtfgo COMPONENT client_dds)
install(FILES
  ${PROJECT_SOURCE_DIR}/include/rtfgo/client.h ${PROJECT_SOURCE_DIR}/include/rtfgo/buffered_sender.h
  ${PROJECT_SOURCE_DIR}/include/rtfgo/status.h ${PROJECT_SOURCE_DIR}/include/rtfgo/time.h
  ${PROJECT_SOURCE_DIR}/include/rtfgo/types.h ${PROJECT_SOURCE_DIR}/include/rtfgo/options.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rtfgo COMPONENT client_dev)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/rtfgo/io DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rtfgo
  COMPONENT client_dev FILES_MATCHING PATTERN "*.h")
install(EXPORT rtfgoTargets NAMESPACE rtfgo:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtfgo COMPONENT client_dev)
configure_package_config_file(rtfgoConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtfgo)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/rtfgoConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rtfgo COMPONENT client_dev)

# rtfgo-stream (tools/stream): dataset streaming over the client.
add_subdirectory(${PROJECT_SOURCE_DIR}/tools/stream ${CMAKE_CURRENT_BINARY_DIR}/stream)
