# libplan (idmp::plan): robot model, CHOMP, reactive field, OMPL/FCL glue on top of idmp::core.
find_package(fcl REQUIRED)
file(GLOB IDMP_PLAN_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(idmp_plan ${IDMP_PLAN_SRC})
add_library(idmp::plan ALIAS idmp_plan)
set_target_properties(idmp_plan PROPERTIES EXPORT_NAME plan OUTPUT_NAME idmp_plan)
target_include_directories(idmp_plan PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  # libidmp's private io/json_visit.hpp (header-only): the same typed JSON assignment as config_json.cpp.
  PRIVATE ${PROJECT_SOURCE_DIR}/libidmp/src)
target_link_libraries(idmp_plan PUBLIC idmp_core ompl::ompl fcl PRIVATE nlohmann_json::nlohmann_json)
idmp_target_flags(idmp_plan)
install(TARGETS idmp_plan EXPORT idmpTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
