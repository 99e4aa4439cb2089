cmake_minimum_required(VERSION 3.22)
project(idmp VERSION 0.1.0 LANGUAGES CXX)

# Every option defaults OFF except the library itself; scripts/ turn on what they need.
option(IDMP_BUILD_TESTS "Build gtest unit tests and the downstream package test" OFF)
option(IDMP_BUILD_EXAMPLES "Build examples/" OFF)
option(IDMP_BUILD_PERF "Build perf/ benchmarks (Google Benchmark)" OFF)
option(IDMP_BUILD_PYTHON "Build the pybind11 module" OFF)
option(IDMP_BUILD_PLAN "Build libplan (needs OMPL and FCL)" ON)
option(IDMP_WERROR "Treat warnings as errors" OFF)
option(IDMP_NATIVE "Compile kernels for the build machine's CPU (-march=native)" ON)
set(IDMP_SANITIZE "" CACHE STRING "Sanitizers: '', 'address' (ASan+UBSan) or 'thread' (TSan)")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

include(cmake/IdmpWarnings.cmake)
include(GNUInstallDirs)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_subdirectory(third_party)
add_subdirectory(libidmp)
if(IDMP_BUILD_PLAN)
  add_subdirectory(libplan)
endif()
add_subdirectory(apps/idmp)

if(IDMP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IDMP_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(IDMP_BUILD_PERF)
  add_subdirectory(perf)
endif()
if(IDMP_BUILD_PYTHON AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()

# Package export: find_package(idmp) -> idmp::idmp (umbrella), idmp::core, idmp::io, idmp::sim, idmp::plan
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/idmpConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/idmpConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/idmp)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/idmpConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/idmpConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/idmpConfigVersion.cmake
  third_party/FindOMPLTarget.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/idmp)
install(EXPORT idmpTargets NAMESPACE idmp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/idmp)
