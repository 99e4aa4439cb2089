find_package(benchmark REQUIRED)
file(GLOB IDMP_BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
idmp_filter_plan_sources(IDMP_BENCH_SRC)
foreach(src ${IDMP_BENCH_SRC})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE idmp benchmark::benchmark nanoflann::nanoflann)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/libidmp/src ${PROJECT_SOURCE_DIR}/libidmp/src/mapping
                                             ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE IDMP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  if(IDMP_BUILD_PLAN)
    target_link_libraries(${name} PRIVATE idmp::plan)
  endif()
  idmp_target_flags(${name})
endforeach()

# Real-data evaluation (not a benchmark, no Google Benchmark): Replica office0 rendered from its mesh.
# This file is only added with IDMP_BUILD_PERF=ON; the data path is compiled in and the program skips
# with a message when the data is absent.
add_executable(eval_replica ${CMAKE_CURRENT_SOURCE_DIR}/eval_replica.cpp ${CMAKE_CURRENT_SOURCE_DIR}/eval_real_support.cpp)
target_link_libraries(eval_replica PRIVATE idmp nlohmann_json::nlohmann_json nanoflann::nanoflann)
target_compile_definitions(eval_replica PRIVATE IDMP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
idmp_target_flags(eval_replica)

# Real-data fidelity evaluation (issue 11 item 4): 7-Scenes redkitchen against the dense 5 mm pixel union.
# Skips with a message when the data is absent.
add_executable(eval_real ${CMAKE_CURRENT_SOURCE_DIR}/eval_real.cpp ${CMAKE_CURRENT_SOURCE_DIR}/eval_real_support.cpp
                         ${CMAKE_CURRENT_SOURCE_DIR}/eval_real_unions.cpp)
target_link_libraries(eval_real PRIVATE idmp nlohmann_json::nlohmann_json nanoflann::nanoflann)
target_compile_definitions(eval_real PRIVATE IDMP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
idmp_target_flags(eval_real)

# Dynamic-scene fidelity against the noise-free pixels the cameras saw (issue 11, open-background arm).
add_executable(eval_dynamic ${CMAKE_CURRENT_SOURCE_DIR}/eval_dynamic.cpp ${CMAKE_CURRENT_SOURCE_DIR}/eval_real_support.cpp)
target_link_libraries(eval_dynamic PRIVATE idmp nlohmann_json::nlohmann_json nanoflann::nanoflann)
idmp_target_flags(eval_dynamic)

# Workcell planning benchmark (issue 10): plain program, needs libplan and the simulator.
if(IDMP_BUILD_PLAN)
  add_executable(workcell_bench ${CMAKE_CURRENT_SOURCE_DIR}/workcell_bench.cpp)
  target_link_libraries(workcell_bench PRIVATE idmp idmp::plan)
  idmp_target_flags(workcell_bench)
  # Safety scan of the same maps: states the field accepts that FCL finds in contact (RESULTS section 67).
  add_executable(workcell_fidelity ${CMAKE_CURRENT_SOURCE_DIR}/workcell_fidelity.cpp)
  target_link_libraries(workcell_fidelity PRIVATE idmp idmp::plan nanoflann::nanoflann)
  idmp_target_flags(workcell_fidelity)
endif()

# Probe of the public field's gradient against its kernel sums (RESULTS section 77).
add_executable(grad_probe ${CMAKE_CURRENT_SOURCE_DIR}/tools/grad17/grad_probe.cpp)
target_link_libraries(grad_probe PRIVATE idmp nanoflann::nanoflann)
target_include_directories(grad_probe PRIVATE ${PROJECT_SOURCE_DIR}/libidmp/src ${PROJECT_SOURCE_DIR}/perf)
idmp_target_flags(grad_probe)
