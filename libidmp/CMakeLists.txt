# libidmp, one target per folder:
#   idmp::core  src/field (GP field, SIMD kernels) + src/mapping + camera/config; Eigen and TBB in its API.
#               Embree is a private, link-only dependency of the mapper's Embree leaf culler.
#   idmp::io    src/io: files (maps, configs, sequences, meshes, PNG); PNG and JSON stay private.
#   idmp::sim   src/sim: the depth-camera simulator (Embree ray casting); reads meshes/PNG through io.
#   idmp::idmp  umbrella (core + io + sim), what most users link.
# The CLI is an application in apps/idmp; the planning suite is libplan (idmp::plan).
set(SRC ${CMAKE_CURRENT_SOURCE_DIR}/src)
file(GLOB IDMP_FIELD_SRC CONFIGURE_DEPENDS ${SRC}/*.cpp ${SRC}/field/*.cpp)
file(GLOB IDMP_SIMD_SRC CONFIGURE_DEPENDS ${SRC}/field/simd/*.cpp ${SRC}/mapping/simd/*.cpp)
file(GLOB IDMP_MAP_SRC CONFIGURE_DEPENDS ${SRC}/mapping/*.cpp)
file(GLOB IDMP_IO_SRC CONFIGURE_DEPENDS ${SRC}/io/*.cpp)
file(GLOB IDMP_SIM_SRC CONFIGURE_DEPENDS ${SRC}/sim/*.cpp)
configure_file(version.hpp.in ${PROJECT_BINARY_DIR}/generated/idmp/version.hpp @ONLY)

function(idmp_component target export_name)
  add_library(${target} ${ARGN})
  add_library(idmp::${export_name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name} OUTPUT_NAME ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${SRC})
  target_compile_features(${target} PUBLIC cxx_std_20)
  idmp_target_flags(${target})
endfunction()

idmp_component(idmp_core core ${IDMP_FIELD_SRC} ${IDMP_SIMD_SRC} ${IDMP_MAP_SRC})
target_link_libraries(idmp_core PUBLIC Eigen3::Eigen TBB::tbb PRIVATE embree)
# Only the Eigen-free SIMD kernels get CPU-specific flags: mixing -march levels across Eigen code
# would change Eigen's alignment ABI between translation units.
if(IDMP_NATIVE)
  set_source_files_properties(${IDMP_SIMD_SRC} PROPERTIES COMPILE_OPTIONS "-march=native;-O3;-fno-math-errno;-fno-trapping-math;-fopenmp-simd")
else()
  set_source_files_properties(${IDMP_SIMD_SRC} PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math;-fopenmp-simd")
endif()
# The coverage fill's kernel reproduces baseline (FMA-free) voxel arithmetic bit for bit: no contraction.
set_property(SOURCE ${SRC}/mapping/simd/coverage_fill_kernel.cpp APPEND PROPERTY COMPILE_OPTIONS "-ffp-contract=off")
# So does the leaf fits' box gather (the distance test of the Eigen units' scalar loop).
set_property(SOURCE ${SRC}/field/simd/box_gather.cpp APPEND PROPERTY COMPILE_OPTIONS "-ffp-contract=off")

idmp_component(idmp_io io ${IDMP_IO_SRC})
target_link_libraries(idmp_io PUBLIC idmp_core PRIVATE PNG::PNG nlohmann_json::nlohmann_json)

idmp_component(idmp_sim sim ${IDMP_SIM_SRC})
target_link_libraries(idmp_sim PUBLIC idmp_core idmp_io PRIVATE embree nanoflann::nanoflann nlohmann_json::nlohmann_json)

add_library(idmp INTERFACE)
add_library(idmp::idmp ALIAS idmp)
set_target_properties(idmp PROPERTIES EXPORT_NAME idmp)
target_link_libraries(idmp INTERFACE idmp_core idmp_io idmp_sim)

install(TARGETS idmp idmp_core idmp_io idmp_sim EXPORT idmpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/generated/idmp/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/idmp)
