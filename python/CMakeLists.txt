# pybind11 module `idmp` (numpy in/out). Built into ${PROJECT_BINARY_DIR}/python so tests and users can
# import it straight from the build tree with PYTHONPATH=<build>/python.
find_package(pybind11 2.10 CONFIG REQUIRED)

file(GLOB IDMP_PY_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# idmp.plan (plan_*.cpp) exists only when libplan is built; without it without_plan.cpp takes their place.
if(IDMP_BUILD_PLAN)
  list(FILTER IDMP_PY_SRC EXCLUDE REGEX "/without_plan\\.cpp$")
else()
  list(FILTER IDMP_PY_SRC EXCLUDE REGEX "/plan_[a-z_]*\\.cpp$")
endif()
pybind11_add_module(idmp_python MODULE ${IDMP_PY_SRC})
set_target_properties(idmp_python PROPERTIES
  OUTPUT_NAME idmp
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(idmp_python PRIVATE idmp)
if(IDMP_BUILD_PLAN)
  target_link_libraries(idmp_python PRIVATE idmp::plan nlohmann_json::nlohmann_json)
endif()
idmp_target_flags(idmp_python)

if(IDMP_BUILD_TESTS)
  # The interpreter is fixed to the system one: it is the one with numpy/pytest from setup.sh.
  set(IDMP_PY_INTERP ${PYTHON_EXECUTABLE})
  if(NOT IDMP_PY_INTERP)
    set(IDMP_PY_INTERP /usr/bin/python3)
  endif()
  add_test(NAME python_tests
    COMMAND ${IDMP_PY_INTERP} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 600)
endif()

# The Python example must keep running: it maps with the self-filter and plans (needs libplan).
if(IDMP_BUILD_TESTS AND IDMP_BUILD_PLAN)
  add_test(NAME python_example_map_and_plan
    COMMAND ${IDMP_PY_INTERP} ${PROJECT_SOURCE_DIR}/examples/python/map_and_plan.py
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_example_map_and_plan PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 600)
endif()
