file(GLOB IDMP_EXAMPLE_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
idmp_filter_plan_sources(IDMP_EXAMPLE_SRC)
foreach(src ${IDMP_EXAMPLE_SRC})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE idmp)
  if(IDMP_BUILD_PLAN)
    target_link_libraries(${name} PRIVATE idmp::plan)
  endif()
  idmp_target_flags(${name})
endforeach()

# The dynamic demo is README command 1's main job: scripts/demo.sh runs ${PROJECT_BINARY_DIR}/bin/idmp_demo.
if(TARGET dynamic_demo)
  set_target_properties(dynamic_demo PROPERTIES OUTPUT_NAME idmp_demo RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(dynamic_demo PRIVATE nlohmann_json::nlohmann_json)
endif()

# Smoke test: the self-filter example maps a simulated sequence with the arm in view and must then plan.
if(IDMP_BUILD_TESTS AND TARGET map_with_robot_in_view)
  add_test(NAME example_map_with_robot_in_view COMMAND map_with_robot_in_view)
  set_tests_properties(example_map_with_robot_in_view PROPERTIES TIMEOUT 600)
endif()
