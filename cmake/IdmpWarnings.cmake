# Project-wide warning and sanitizer flags, applied per target with idmp_target_flags().
function(idmp_target_flags tgt)
  target_compile_options(${tgt} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
  if(IDMP_WERROR)
    target_compile_options(${tgt} PRIVATE -Werror)
  endif()
endfunction()

if(IDMP_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(IDMP_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT IDMP_SANITIZE STREQUAL "")
  message(FATAL_ERROR "IDMP_SANITIZE must be '', 'address' or 'thread', got '${IDMP_SANITIZE}'")
endif()

# Drops from the list named `var` the sources that need libplan when it is not built: a source needs
# it when it includes an idmp/plan/, FCL or OMPL header, or a test/perf fixture built on one. One rule for tests,
# examples and benchmarks, so a plan-off build never tries to compile them.
function(idmp_filter_plan_sources var)
  if(IDMP_BUILD_PLAN)
    return()
  endif()
  set(kept "")
  foreach(src ${${var}})
    file(STRINGS ${src} hits REGEX "#include [<\"](idmp/plan/|fcl/|ompl/|support/plan_fixtures|support/robot_scene|workcell_scene)")
    if(NOT hits)
      list(APPEND kept ${src})
    endif()
  endforeach()
  set(${var} ${kept} PARENT_SCOPE)
endfunction()
