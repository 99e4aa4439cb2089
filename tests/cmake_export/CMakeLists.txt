cmake_minimum_required(VERSION 3.22)
project(idmp_consumer LANGUAGES CXX)
# A downstream project as a user writes it: find_package(idmp), then link the targets it needs.
find_package(idmp REQUIRED)
enable_testing()
# Everything through the umbrella target and header.
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE idmp::idmp)
add_test(NAME consumer COMMAND consumer)
# Only the core (field + mapper): must build and link without naming io, sim or plan.
add_executable(consumer_core core_main.cpp)
target_link_libraries(consumer_core PRIVATE idmp::core)
add_test(NAME consumer_core COMMAND consumer_core)
if(IDMP_EXPECT_PLAN)
  add_executable(consumer_plan plan_main.cpp)
  target_link_libraries(consumer_plan PRIVATE idmp::plan)
  add_test(NAME consumer_plan COMMAND consumer_plan)
endif()
