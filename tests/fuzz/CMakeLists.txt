# Standalone libFuzzer build of the io parsers (run_fuzzers.sh drives it). Kept out of the main build:
# it needs clang and instruments only the parser sources, compiled straight from libidmp/src.
cmake_minimum_required(VERSION 3.22)
project(idmp_fuzz CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

get_filename_component(IDMP_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
set(S ${IDMP_ROOT}/libidmp/src)
# clang < 16 cannot capture structured bindings in lambdas (P1091R3), which io/config_json.cpp does.
# Rather than leave the config parser uninstrumented (compiled by gcc), compile a copy with that one
# binding spelled out; the copy is regenerated whenever the original changes.
set(CFG_JSON ${S}/io/config_json.cpp)
if(CMAKE_CXX_COMPILER_VERSION VERSION_LESS 16)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CFG_JSON})
  file(READ ${CFG_JSON} CFG_SRC)
  string(REPLACE "for (const auto& [key, value] : obj.items()) {"
    "for (const auto& kv_ : obj.items()) {\n    const std::string& key = kv_.key();\n    const json& value = kv_.value();"
    CFG_SRC "${CFG_SRC}")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/config_json_clang14.cpp "${CFG_SRC}")
  set(CFG_JSON ${CMAKE_CURRENT_BINARY_DIR}/config_json_clang14.cpp)
endif()

# The parsers plus what they call (config validation, kernel/cull names, scenario validation and
# motions); nothing of the GP core and no Embree.
add_library(idmp_fuzz_io STATIC
  ${S}/config.cpp ${S}/camera.cpp ${S}/mapping/mapper_config.cpp
  ${CFG_JSON} ${S}/io/png.cpp ${S}/io/points_io.cpp ${S}/io/points_io_ply.cpp
  ${S}/io/mesh_io.cpp ${S}/io/ply_reader.cpp ${S}/io/sequence_reader_parse.cpp
  ${S}/io/file_check.cpp ${S}/io/atomic_write.cpp ${S}/io/map_file.cpp
  ${S}/sim/scenario_json.cpp ${S}/sim/scenario.cpp ${S}/sim/motion.cpp)
# ${S}/io too: the clang-14 copy of config_json.cpp lives in the build dir but includes its io/ siblings.
target_include_directories(idmp_fuzz_io PUBLIC ${IDMP_ROOT}/libidmp/include PRIVATE ${S} ${S}/io)
target_link_libraries(idmp_fuzz_io PUBLIC Eigen3::Eigen PRIVATE PNG::PNG nlohmann_json::nlohmann_json)

set(SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
target_compile_options(idmp_fuzz_io PUBLIC ${SAN} -g -O1 PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(idmp_fuzz_io PUBLIC -fsanitize=address,undefined)

foreach(t png pose intrinsics ply config map scenario)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${t} PRIVATE idmp_fuzz_io)
endforeach()

# Valid example inputs written with the library's own writers: libFuzzer mutates from real formats
# instead of rediscovering PNG chunks and PLY headers from nothing.
add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds PRIVATE idmp_fuzz_io)
