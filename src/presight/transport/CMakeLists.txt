presight_add_library(transport
  SRCS link_emulator.cc
  HDRS link_emulator.h
  DEPS presight::util)

presight_add_test(transport_link_emulator_test SRCS link_emulator_test.cc DEPS presight::transport)
