# rtfgo_dds_wire (rtfgo::dds_wire): the DDS wire layer shared by the server,
# the client library and the tools - the C types generated from rtfgo.idl, the
# topic names and QoS of proto/README.md, the embedded loopback-only Cyclone
# config and participant creation with it, and rtfgo <-> IDL conversions.
# Added by the top-level CMakeLists.txt before server/ and client/. Needs only
# the public headers (no rtfgo library): the client links it into a shared library.
find_package(CycloneDDS REQUIRED)

# Generated code is compiled without our warning flags. PIC: the shared client
# library links these static archives.
idlc_generate(TARGET rtfgo_dds_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/rtfgo.idl DEFAULT_EXTENSIBILITY final)
add_library(rtfgo_dds_types STATIC)
target_link_libraries(rtfgo_dds_types PRIVATE $<BUILD_INTERFACE:rtfgo_dds_idl> PUBLIC CycloneDDS::ddsc)
target_include_directories(rtfgo_dds_types PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
set_target_properties(rtfgo_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(rtfgo_dds_wire STATIC dds_wire.cc)
add_library(rtfgo::dds_wire ALIAS rtfgo_dds_wire)
target_include_directories(rtfgo_dds_wire PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(rtfgo_dds_wire PUBLIC rtfgo_dds_types Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:rtfgo_warnings>)
add_dependencies(rtfgo_dds_wire rtfgo_dds_idl_generate)
set_target_properties(rtfgo_dds_wire PROPERTIES POSITION_INDEPENDENT_CODE ON)
