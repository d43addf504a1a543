# rtfgo-server: the estimator as a service (issue 3). Layering: rtfgo_server_core
# = service API + session manager + adapters (HTTP via cpp-httplib, DDS via
# Cyclone DDS); the estimator core stays free of transport/JSON/DDS includes.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The session store's embedded backend (server/sqlite_store.h): Debian libsqlite3-dev.
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
# Its shared backend (server/postgres_store.h, --store postgres://...): Debian libpq-dev.
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
find_package(Threads REQUIRED)

# GET /openapi.json: the contract compiled in (server/api_docs.h).
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/openapi_data.cc
  COMMAND ${CMAKE_COMMAND} -DINPUT=${PROJECT_SOURCE_DIR}/proto/openapi.json
    -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/openapi_data.cc -DFUNCTION=openapiJson -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/proto/openapi.json ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake VERBATIM)
# GET /docs: Redoc's standalone bundle from npm, fetched at build time only (the
# page then needs no network). Off without npm; CI turns it on.
option(RTFGO_API_DOCS "Bundle the /docs page (npm install of Redoc at build time)" OFF)
set(RTFGO_REDOC_VERSION 2.5.0)
set(RTFGO_PLAYWRIGHT_VERSION 1.49.1)
if(RTFGO_API_DOCS)
  find_program(RTFGO_NPM npm REQUIRED)
  set(redoc_dir ${CMAKE_CURRENT_BINARY_DIR}/redoc-${RTFGO_REDOC_VERSION})
  set(redoc_js ${redoc_dir}/node_modules/redoc/bundles/redoc.standalone.js)
  add_custom_command(OUTPUT ${redoc_js}
    COMMAND ${RTFGO_NPM} install --prefix ${redoc_dir} --no-audit --no-fund --no-save --silent redoc@${RTFGO_REDOC_VERSION}
      playwright-core@${RTFGO_PLAYWRIGHT_VERSION}
    COMMENT "npm install redoc@${RTFGO_REDOC_VERSION} and playwright-core (the /docs page and its test)" VERBATIM)
  # The bundle's one network load, the "API docs by Redocly" logo from Redocly's CDN,
  # becomes an inline blank image: the page loads nothing from another host.
  set(redoc_replace "-DREPLACE_FROM=https://cdn.redoc.ly/redoc/logo-mini.svg"
    "-DREPLACE_TO=data:image/svg+xml,%3Csvg xmlns='http://www.w3.org/2000/svg'/%3E")
  set(RTFGO_NODE_MODULES ${redoc_dir}/node_modules CACHE INTERNAL "npm packages of the /docs page test")
else()
  set(redoc_js "")
  set(redoc_replace "")
  set(RTFGO_NODE_MODULES "" CACHE INTERNAL "npm packages of the /docs page test")
endif()
# Switching the option regenerates the embedded bundle (the stamp changes with it).
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/redoc_input.txt CONTENT "${redoc_js}\n")
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/redoc_data.cc
  COMMAND ${CMAKE_COMMAND} -DINPUT=${redoc_js} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/redoc_data.cc
    -DFUNCTION=redocBundle ${redoc_replace} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  DEPENDS ${redoc_js} ${CMAKE_CURRENT_BINARY_DIR}/redoc_input.txt ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake VERBATIM)

# DDS through the shared wire layer (proto/CMakeLists.txt: IDL types, QoS, the
# embedded loopback-only config).
add_library(rtfgo_server_core
  server_config.cc session.cc worker_pool.cc session_manager.cc metrics.cc service.cc service_ingest.cc
  service_recovery.cc batch_codec.cc sqlite_store.cc postgres_pool.cc postgres_store.cc json_codec.cc
  json_codec_parse.cc json_codec_raw.cc json_limits.cc http_request_checks.cc http_connection.cc http_server.cc dds_adapter.cc
  api_docs.cc ${CMAKE_CURRENT_BINARY_DIR}/openapi_data.cc ${CMAKE_CURRENT_BINARY_DIR}/redoc_data.cc)
add_library(rtfgo::server ALIAS rtfgo_server_core)
target_include_directories(rtfgo_server_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rtfgo_server_core
  PUBLIC rtfgo::estimator rtfgo::io rtfgo::gnss rtfgo::dds_wire nlohmann_json::nlohmann_json PkgConfig::HTTPLIB Threads::Threads
  PRIVATE PkgConfig::SQLITE3 PkgConfig::LIBPQ rtfgo_warnings)
add_dependencies(rtfgo_server_core rtfgo_dds_idl_generate)
target_compile_definitions(rtfgo_server_core PUBLIC RTFGO_HAVE_DDS=1)

add_executable(rtfgo-server main.cc)
target_link_libraries(rtfgo-server PRIVATE rtfgo::server rtfgo_warnings)
