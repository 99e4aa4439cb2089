find_package(GTest REQUIRED)
include(GoogleTest)
# One gtest binary per component file keeps ownership clear; all share tests/support.
# Tests may include library internals (src/) to pin fast paths against brute force; test_cli_* call
# the CLI's own rules (idmp_app).
file(GLOB IDMP_TEST_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
idmp_filter_plan_sources(IDMP_TEST_SRC)
foreach(src ${IDMP_TEST_SRC})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE idmp GTest::gtest GTest::gtest_main)
  if(IDMP_BUILD_PLAN)
    target_link_libraries(${name} PRIVATE idmp::plan)
  endif()
  if(name STREQUAL "test_io_png_reuse")  # writes files with libpng itself (interlaced ones too)
    target_link_libraries(${name} PRIVATE PNG::PNG)
  endif()
  if(name MATCHES "^test_cli")
    target_link_libraries(${name} PRIVATE idmp_app)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/libidmp/src
                                             ${PROJECT_SOURCE_DIR}/libidmp/src/mapping)
  target_compile_definitions(${name} PRIVATE IDMP_TEST_BINARY_DIR="${PROJECT_BINARY_DIR}" IDMP_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                                IDMP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  idmp_target_flags(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# Downstream package test: install into a scratch prefix, then configure and build a consumer with
# find_package(idmp) exactly as a user would.
if(NOT IDMP_SANITIZE)
  add_test(NAME cmake_export_install
    COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${PROJECT_BINARY_DIR}/export_prefix)
  add_test(NAME cmake_export_consumer
    COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/cmake_export
            ${PROJECT_BINARY_DIR}/export_consumer --build-generator ${CMAKE_GENERATOR}
            --build-options -DCMAKE_PREFIX_PATH=${PROJECT_BINARY_DIR}/export_prefix -DIDMP_EXPECT_PLAN=${IDMP_BUILD_PLAN}
            --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
  set_tests_properties(cmake_export_consumer PROPERTIES DEPENDS cmake_export_install)
  set_tests_properties(cmake_export_install PROPERTIES FIXTURES_SETUP idmp_export)
  set_tests_properties(cmake_export_consumer PROPERTIES FIXTURES_REQUIRED idmp_export)
endif()

find_program(IDMP_PYTEST_PYTHON /usr/bin/python3)
