find_package(GTest REQUIRED)
include(GoogleTest)

# Per-test timeout, s. The Debug sanitizer trees run the Eigen/Ceres-heavy
# tests 5-10x slower than Release.
if(RTFGO_SANITIZE)
  set(RTFGO_TEST_TIMEOUT 1800)
else()
  set(RTFGO_TEST_TIMEOUT 300)
endif()

# Every tests/<name>_test.cc is one GoogleTest binary.
# Tests that need the core's private headers include them as "estimator/...".
file(GLOB RTFGO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${RTFGO_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE rtfgo::estimator rtfgo::io rtfgo::eval rtfgo::sim rtfgo::replay rtfgo::netns
    Ceres::ceres PkgConfig::GEOGRAPHICLIB nlohmann_json::nlohmann_json
    GTest::gtest GTest::gtest_main rtfgo_warnings)
  # Label "threads": the server, client and load tests (worker pools, DDS
  # listeners, pollers), the set .ci/sanitize runs under ThreadSanitizer.
  set(labels unit)
  if(name MATCHES "^(server_|client_|load_)")
    set(labels threads)
  endif()
  gtest_discover_tests(${name}
    PROPERTIES TIMEOUT ${RTFGO_TEST_TIMEOUT} LABELS ${labels}
      ENVIRONMENT "RTFGO_SOURCE_DIR=${PROJECT_SOURCE_DIR};RTFGO_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data"
    DISCOVERY_TIMEOUT 60)
endforeach()

# Server tests (tests/server_*_test.cc) also link the server library (server/).
foreach(src ${RTFGO_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^server_")
    target_link_libraries(${name} PRIVATE rtfgo::server)
    add_dependencies(${name} rtfgo-server)  # server_sigterm_test runs the executable
    if(name STREQUAL "server_help_test")
      add_dependencies(${name} rtfgo-stream rtfgo-replay rtfgo-load rtfgo-experiments rtfgo-allan rtfgo-spp)
    endif()
  endif()
  if(name STREQUAL "server_cluster_test")
    target_link_libraries(${name} PRIVATE rtfgo::load)  # the load tester's simulated workload
  endif()
endforeach()

# The /docs page test drives headless Chromium with the playwright-core the build
# installed next to Redoc (server/CMakeLists.txt, RTFGO_API_DOCS).
target_compile_definitions(server_api_docs_test PRIVATE RTFGO_NODE_MODULES="${RTFGO_NODE_MODULES}")
add_dependencies(replay_cli_test rtfgo-replay)  # runs the executable
target_link_libraries(tools_metrics_json_test PRIVATE rtfgo::metrics_json)

# Client tests (tests/client_*_test.cc) also link the client (client/), the
# streaming library (tools/stream) and the server they run in-process.
foreach(src ${RTFGO_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^client_")
    target_link_libraries(${name} PRIVATE rtfgo::client rtfgo::server rtfgo::stream)
    if(name STREQUAL "client_durable_test" OR name STREQUAL "client_durable_postgres_test")
      add_dependencies(${name} rtfgo-server)  # runs the executable
    endif()
    if(name STREQUAL "client_install_test" AND RTFGO_SANITIZE)
      target_compile_definitions(${name} PRIVATE RTFGO_TEST_SANITIZERS="${rtfgo_sanitizers}")
    endif()
  endif()
endforeach()

# GNSS tests (tests/gnss_*_test.cc) also link rtfgo::gnss and the rtfgo-spp run.
foreach(src ${RTFGO_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^gnss_")
    target_link_libraries(${name} PRIVATE rtfgo::gnss rtfgo::spp_run)
  endif()
endforeach()

# Plot and experiment-runner tests (tests/plot_*_test.cc, tests/experiments_*_test.cc,
# tests/plot_test.cc, tests/experiments_test.cc) link tools/plot and tools/experiments.
foreach(src ${RTFGO_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^plot_")
    target_link_libraries(${name} PRIVATE rtfgo::plot)
  endif()
  if(name MATCHES "^experiments_")
    target_link_libraries(${name} PRIVATE rtfgo::experiments rtfgo::plot)
  endif()
endforeach()
