# pybind11 module `idmp` (numpy in/out). Built into ${PROJECT_BINARY_DIR}/python so tests and users can
# import it straight from the build tree with PYTHONPATH=<build>/python.
find_package(pybind11 2.10 CONFIG REQUIRED)

file(GLOB IDMP_PY_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(idmp_python MODULE ${IDMP_PY_SRC})
set_target_properties(idmp_python PROPERTIES
  OUTPUT_NAME idmp
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(idmp_python PRIVATE idmp)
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
