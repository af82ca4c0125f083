execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE PRESIGHT_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT PRESIGHT_GIT_REVISION)
  set(PRESIGHT_GIT_REVISION unknown)
endif()
if(PRESIGHT_SANITIZE)
  set(PRESIGHT_SANITIZE_BOOL true)
else()
  set(PRESIGHT_SANITIZE_BOOL false)
endif()
configure_file(build_info.cc.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc @ONLY)

presight_add_library(util
  SRCS status.cc clock.cc logging.cc config.cc progress.cc random.cc text.cc file.cc ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc
  HDRS status.h clock.h logging.h config.h progress.h random.h build_info.h text.h file.h
  DEPS spdlog::spdlog fmt::fmt Threads::Threads
  PRIVATE_DEPS yaml-cpp)

presight_add_test(util_status_test SRCS status_test.cc DEPS presight::util)
presight_add_test(util_clock_test SRCS clock_test.cc DEPS presight::util)
presight_add_test(util_logging_test SRCS logging_test.cc DEPS presight::util)
presight_add_test(util_config_test SRCS config_test.cc DEPS presight::util)
presight_add_test(util_progress_test SRCS progress_test.cc DEPS presight::util)
presight_add_test(util_text_test SRCS text_test.cc DEPS presight::util)
presight_add_test(util_file_test SRCS file_test.cc DEPS presight::util)
