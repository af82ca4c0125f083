# Test support: not a module of the installed package.
if(PRESIGHT_BUILD_TESTS)
  add_library(presight_testing STATIC testing.cc test_main.cc testing.h)
  add_library(presight::testing ALIAS presight_testing)
  target_include_directories(presight_testing PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(presight_testing PUBLIC GTest::gtest GTest::gmock presight::util Eigen3::Eigen opencv_core)
  target_compile_definitions(presight_testing PRIVATE PRESIGHT_TEST_DATA_DIR="${PRESIGHT_DATA_DIR}")
  presight_set_warnings(presight_testing)
  # Counting operator new/delete for no-allocation tests: an object library, so that the replacement
  # functions are always linked into the test binary.
  add_library(presight_testing_allocation OBJECT allocation_counter.cc allocation_counter.h)
  add_library(presight::testing_allocation ALIAS presight_testing_allocation)
  target_include_directories(presight_testing_allocation PUBLIC ${PROJECT_SOURCE_DIR}/src)
  presight_set_warnings(presight_testing_allocation)
endif()
