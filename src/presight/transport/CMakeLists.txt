presight_add_library(transport
  SRCS link_emulator.cc messages.cc wire.cc dds.cc clock_sync.cc image_messages.cc
  HDRS link_emulator.h messages.h dds.h topics.h clock_sync.h image_messages.h
  DEPS presight::util presight::image
  PRIVATE_DEPS CycloneDDS::ddsc)

# C types of the IDL messages, generated into the build tree and compiled into presight_transport
# (a private detail: no public header includes them). The generated C files build as an object
# library of their own, outside presight's C++ warning flags.
set(PRESIGHT_TRANSPORT_IDL
  idl/builtin_interfaces.idl idl/std_msgs.idl idl/geometry_msgs.idl idl/sensor_msgs.idl idl/presight_msgs.idl)
idlc_generate(TARGET presight_transport_idl FILES ${PRESIGHT_TRANSPORT_IDL}
              INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/idl DEFAULT_EXTENSIBILITY final)
get_target_property(PRESIGHT_TRANSPORT_IDL_SOURCES presight_transport_idl INTERFACE_SOURCES)
list(FILTER PRESIGHT_TRANSPORT_IDL_SOURCES INCLUDE REGEX "\\.c$")
add_library(presight_transport_idl_objects OBJECT ${PRESIGHT_TRANSPORT_IDL_SOURCES})
target_link_libraries(presight_transport_idl_objects PRIVATE CycloneDDS::ddsc)
target_sources(presight_transport PRIVATE $<TARGET_OBJECTS:presight_transport_idl_objects>)
target_include_directories(presight_transport PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(presight_transport presight_transport_idl_generate)

presight_add_test(transport_link_emulator_test SRCS link_emulator_test.cc DEPS presight::transport)
presight_add_test(transport_messages_test SRCS messages_test.cc DEPS presight::transport)
presight_add_test(transport_clock_sync_test SRCS clock_sync_test.cc DEPS presight::transport)
# The DDS test also writes malformed samples with the raw C API, as a foreign writer would.
presight_add_test(transport_dds_test SRCS dds_test.cc DEPS presight::transport CycloneDDS::ddsc)
if(TARGET transport_dds_test)
  target_include_directories(transport_dds_test PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
  add_dependencies(transport_dds_test presight_transport_idl_generate)
endif()

# Recordings of sessions in SQLite files (recording.h).
find_package(SQLite3 REQUIRED)
target_sources(presight_transport PRIVATE recording.cc recording.h)
target_link_libraries(presight_transport PRIVATE SQLite::SQLite3)
install(FILES recording.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/presight/transport)
# The test garbles rows with the SQLite C API, as a damaged file would hold them.
presight_add_test(transport_recording_test SRCS recording_test.cc DEPS presight::transport SQLite::SQLite3)

# DDS Security: certificate authority, identities, signed governance and permissions (security.h).
target_sources(presight_transport PRIVATE security.cc security.h)
install(FILES security.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/presight/transport)
presight_add_test(transport_security_test SRCS security_test.cc DEPS presight::transport)

# Bandwidth-adaptive image coding (adaptive_coding.h).
target_sources(presight_transport PRIVATE adaptive_coding.cc adaptive_coding.h)
target_link_libraries(presight_transport PUBLIC presight::geometry)
install(FILES adaptive_coding.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/presight/transport)
presight_add_test(transport_adaptive_coding_test SRCS adaptive_coding_test.cc DEPS presight::transport)
