# cmake --install and the Debian packages (CPack DEB), included last by the
# top-level CMakeLists.txt. Components (docs/install.md):
#   server      rtfgo-server, the tools, the configs, the bundled dataset, the systemd
#               unit and its /etc/rtfgo/server.json              -> Debian package rtfgo
#   client      librtfgo_client.so, librtfgo_client_io.so       -> librtfgo-client
#   client_dds  the client's DDS plugin (rtfgo/librtfgo_client_dds.so) -> librtfgo-client-dds
#   client_dev  headers, .so links, CMake package (client/CMakeLists.txt) -> librtfgo-client-dev
include(GNUInstallDirs)

set(RTFGO_PROGRAMS rtfgo-server rtfgo-stream rtfgo-replay rtfgo-load rtfgo-experiments rtfgo-allan rtfgo-spp)
# rtfgo-stream links the shared client: find it from bin/ wherever the prefix is
# (an extracted package root too), not through the loader's cache.
file(RELATIVE_PATH rtfgo_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(rtfgo-stream PROPERTIES INSTALL_RPATH "$ORIGIN/${rtfgo_bin_to_lib}")
install(TARGETS ${RTFGO_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)

# share/rtfgo: the configs as in config/ (estimator.json = the built-in defaults,
# the IMU presets, server.json) and the bundled dataset (deploy/demo.sh's).
set(rtfgo_share ${CMAKE_INSTALL_DATADIR}/rtfgo)
install(FILES config/estimator.json config/server.json config/README.md DESTINATION ${rtfgo_share}
  COMPONENT server)
install(DIRECTORY config/imu-presets DESTINATION ${rtfgo_share} COMPONENT server)
install(DIRECTORY tests/data/drive-0708 DESTINATION ${rtfgo_share}/data COMPONENT server)

# The systemd unit and its config, with the paths of this install, computed at
# install time (cmake --install --prefix P, or CPack's /usr): the config goes to
# /etc/rtfgo for the prefix /usr (the FHS place), else to P/etc/rtfgo; the unit
# to P/lib/systemd/system (both in systemd's unit path for /usr and /usr/local).
set(rtfgo_unit_code [[
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(rtfgo_etc "/etc/rtfgo")
  else()
    set(rtfgo_etc "${CMAKE_INSTALL_PREFIX}/etc/rtfgo")
  endif()
  set(RTFGO_SERVER_EXE "${CMAKE_INSTALL_PREFIX}/@BINDIR@/rtfgo-server")
  set(RTFGO_SERVER_CONFIG "${rtfgo_etc}/server.json")
  configure_file("@SRC@/deploy/rtfgo-server.service.in" "@BIN@/rtfgo-server.service" @ONLY)
  file(INSTALL "@SRC@/config/server.json" DESTINATION "${rtfgo_etc}")
  file(INSTALL "@BIN@/rtfgo-server.service" DESTINATION "${CMAKE_INSTALL_PREFIX}/lib/systemd/system")
]])
string(REPLACE "@SRC@" "${PROJECT_SOURCE_DIR}" rtfgo_unit_code "${rtfgo_unit_code}")
string(REPLACE "@BIN@" "${PROJECT_BINARY_DIR}" rtfgo_unit_code "${rtfgo_unit_code}")
string(REPLACE "@BINDIR@" "${CMAKE_INSTALL_BINDIR}" rtfgo_unit_code "${rtfgo_unit_code}")
install(CODE "${rtfgo_unit_code}" COMPONENT server)

# --- Debian packages: cpack -G DEB in the build directory (.ci/package-check) ---
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME rtfgo)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "rtfgo developers <rtfgo@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "GNSS/IMU fixed-lag smoother localization service")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL server client client_dds client_dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# Depends from the ELF NEEDED entries (dpkg-shlibdeps), plus the ones below.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Our own shared libraries are in another of these packages: dpkg-shlibdeps finds
# them in the build tree (-l) and the version lock below is their dependency.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${PROJECT_BINARY_DIR}/client)
# librtfgo-client ships a shlibs file, so that other packages' dpkg-shlibdeps find it.
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_SERVER_PACKAGE_NAME rtfgo)
set(CPACK_DEBIAN_CLIENT_PACKAGE_NAME librtfgo-client)
set(CPACK_DEBIAN_CLIENT_DDS_PACKAGE_NAME librtfgo-client-dds)
set(CPACK_DEBIAN_CLIENT_DEV_PACKAGE_NAME librtfgo-client-dev)
set(CPACK_DEBIAN_CLIENT_PACKAGE_SECTION libs)
set(CPACK_DEBIAN_CLIENT_DDS_PACKAGE_SECTION libs)
set(CPACK_DEBIAN_CLIENT_DEV_PACKAGE_SECTION libdevel)
set(CPACK_COMPONENT_SERVER_DESCRIPTION
  "rtfgo-server (HTTP and DDS sessions), rtfgo-stream, rtfgo-replay, rtfgo-load, rtfgo-experiments, rtfgo-allan, rtfgo-spp, the configs and a systemd unit")
set(CPACK_COMPONENT_CLIENT_DESCRIPTION "C++ client library of rtfgo-server (HTTP) with the data readers and typed estimator options")
set(CPACK_COMPONENT_CLIENT_DDS_DESCRIPTION "DDS transport of the rtfgo client (Cyclone DDS), loaded by dds:// clients")
set(CPACK_COMPONENT_CLIENT_DEV_DESCRIPTION "headers and CMake package (find_package(rtfgo)) of the rtfgo client")
# Our own packages, version-locked (the DDS plugin and the client are one build).
set(CPACK_DEBIAN_ENABLE_COMPONENT_DEPENDS ON)
set(CPACK_COMPONENT_SERVER_DEPENDS client client_dds)
set(CPACK_COMPONENT_CLIENT_DDS_DEPENDS client)
set(CPACK_COMPONENT_CLIENT_DEV_DEPENDS client)
set(CPACK_DEBIAN_CLIENT_DEV_PACKAGE_DEPENDS "libeigen3-dev")
set(CPACK_DEBIAN_CLIENT_PACKAGE_SUGGESTS "librtfgo-client-dds")
# Figures (--plot) run gnuplot; a shared session store is PostgreSQL.
set(CPACK_DEBIAN_SERVER_PACKAGE_RECOMMENDS "gnuplot-nox")
set(CPACK_DEBIAN_SERVER_PACKAGE_SUGGESTS "postgresql")
# /etc/rtfgo/server.json is the admin's: dpkg keeps local edits on upgrade.
file(WRITE ${PROJECT_BINARY_DIR}/debian-rtfgo/conffiles "/etc/rtfgo/server.json\n")
set(CPACK_DEBIAN_SERVER_PACKAGE_CONTROL_EXTRA ${PROJECT_BINARY_DIR}/debian-rtfgo/conffiles)
include(CPack)
