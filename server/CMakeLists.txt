# rtfgo-server: the estimator as a service (issue 3). Layering: rtfgo_server_core
# = service API + session manager + adapters (HTTP via cpp-httplib, DDS via
# Cyclone DDS); the estimator core stays free of transport/JSON/DDS includes.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The session store's embedded backend (server/sqlite_store.h): Debian libsqlite3-dev.
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
# Its shared backend (server/postgres_store.h, --store postgres://...): Debian libpq-dev.
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
find_package(Threads REQUIRED)

# DDS through the shared wire layer (proto/CMakeLists.txt: IDL types, QoS, the
# embedded loopback-only config).
add_library(rtfgo_server_core
  server_config.cc session.cc worker_pool.cc session_manager.cc metrics.cc service.cc service_ingest.cc
  service_recovery.cc batch_codec.cc sqlite_store.cc postgres_pool.cc postgres_store.cc json_codec.cc
  json_codec_parse.cc json_codec_raw.cc json_limits.cc http_request_checks.cc http_connection.cc http_server.cc dds_adapter.cc)
add_library(rtfgo::server ALIAS rtfgo_server_core)
target_include_directories(rtfgo_server_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_server_core
  PUBLIC rtfgo::estimator rtfgo::io rtfgo::gnss rtfgo::dds_wire nlohmann_json::nlohmann_json PkgConfig::HTTPLIB Threads::Threads
  PRIVATE PkgConfig::SQLITE3 PkgConfig::LIBPQ rtfgo_warnings)
add_dependencies(rtfgo_server_core rtfgo_dds_idl_generate)
target_compile_definitions(rtfgo_server_core PUBLIC RTFGO_HAVE_DDS=1)

add_executable(rtfgo-server main.cc)
target_link_libraries(rtfgo-server PRIVATE rtfgo::server rtfgo_warnings)
