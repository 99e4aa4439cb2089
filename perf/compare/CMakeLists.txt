# Standalone comparison project (issue 6). NOT part of the main build: the top-level CMakeLists never
# add_subdirectory()s it, so CI never compiles it. Build it with ./run.sh (or build_and_run.sh), which
# installs an already-built libidmp into a prefix and points find_package(idmp) at it.
cmake_minimum_required(VERSION 3.22)
project(idmp_compare CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# The installed libidmp package (cmake --install <build> --prefix <prefix>; -DCMAKE_PREFIX_PATH=<prefix>).
find_package(idmp REQUIRED)
find_package(octomap REQUIRED)
find_package(dynamicEDT3D REQUIRED)
find_package(nanoflann REQUIRED)
find_package(TBB REQUIRED)

# IDMP_SOURCE_DIR: only for the (non-installed) declaration of detail::backproject_downsample, whose
# symbol is in libidmp.a. Peers use it so every method gets exactly the same downsampled points.
set(IDMP_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "libidmp source tree")

add_executable(idmp_compare compare_main.cpp adapter_idmp.cpp adapter_octomap_edt.cpp adapter_kdtree.cpp)
target_include_directories(idmp_compare PRIVATE ${IDMP_SOURCE_DIR}/libidmp/src ${OCTOMAP_INCLUDE_DIRS}
                           ${DYNAMICEDT3D_INCLUDE_DIRS})
target_link_libraries(idmp_compare PRIVATE idmp::idmp ${OCTOMAP_LIBRARIES} ${DYNAMICEDT3D_LIBRARIES}
                      nanoflann::nanoflann TBB::tbb)
