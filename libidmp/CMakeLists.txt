# libidmp: the core field (no I/O) plus io/ and sim/ clients compiled into the same library.
file(GLOB IDMP_CORE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB IDMP_IO_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp)
file(GLOB IDMP_SIM_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/sim/*.cpp)
file(GLOB IDMP_SIMD_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/simd/*.cpp)
file(GLOB IDMP_MAP_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/mapping/*.cpp)

add_library(idmp ${IDMP_CORE_SRC} ${IDMP_IO_SRC} ${IDMP_SIM_SRC} ${IDMP_MAP_SRC} ${IDMP_SIMD_SRC})
add_library(idmp::idmp ALIAS idmp)
set_target_properties(idmp PROPERTIES EXPORT_NAME idmp OUTPUT_NAME idmp)
configure_file(version.hpp.in ${PROJECT_BINARY_DIR}/generated/idmp/version.hpp @ONLY)
target_include_directories(idmp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(idmp PUBLIC Eigen3::Eigen TBB::tbb embree
  PRIVATE nanoflann::nanoflann PNG::PNG nlohmann_json::nlohmann_json)
target_compile_features(idmp PUBLIC cxx_std_20)
idmp_target_flags(idmp)
# Only the Eigen-free SIMD kernels get CPU-specific flags: mixing -march levels across Eigen code
# would change Eigen's alignment ABI between translation units.
if(IDMP_NATIVE)
  set_source_files_properties(${IDMP_SIMD_SRC} PROPERTIES COMPILE_OPTIONS "-march=native;-O3;-fno-math-errno;-fno-trapping-math;-fopenmp-simd")
else()
  set_source_files_properties(${IDMP_SIMD_SRC} PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-fno-trapping-math;-fopenmp-simd")
endif()

install(TARGETS idmp EXPORT idmpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/generated/idmp/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/idmp)

