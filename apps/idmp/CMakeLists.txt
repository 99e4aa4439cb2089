# The `idmp` command line, an application on top of the libraries: idmp::core/io/sim for every
# command, idmp::plan for `idmp plan` and `idmp run --robot`. Without libplan, without_plan.cpp takes
# the place of the two libplan files, so the command set and the link are the same in every build.
set(IDMP_APP_SRC cli_args.cpp cli_common.cpp cli_config.cpp cmd_config.cpp cmd_query.cpp cmd_run.cpp
                 cmd_simulate.cpp cmd_slice.cpp run_report.cpp)
if(IDMP_BUILD_PLAN)
  list(APPEND IDMP_APP_SRC cmd_plan.cpp run_robot.cpp)
else()
  list(APPEND IDMP_APP_SRC without_plan.cpp)
endif()
# The commands as a library (not installed) so tests can call the CLI's own rules directly.
add_library(idmp_app STATIC ${IDMP_APP_SRC})
target_include_directories(idmp_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(idmp_app PUBLIC idmp::core idmp::io idmp::sim nlohmann_json::nlohmann_json)
if(IDMP_BUILD_PLAN)
  target_link_libraries(idmp_app PUBLIC idmp::plan)
endif()
idmp_target_flags(idmp_app)

add_executable(idmp_cli main.cpp)
set_target_properties(idmp_cli PROPERTIES OUTPUT_NAME idmp RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(idmp_cli PRIVATE idmp_app)
idmp_target_flags(idmp_cli)
install(TARGETS idmp_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
