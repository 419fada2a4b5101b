# Compiler warnings, warnings-as-errors and sanitizers for every cavern target.
add_library(cavern_warnings INTERFACE)
target_compile_options(cavern_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local
                                                 -Wno-missing-field-initializers)
if(CAVERN_WERROR)
  target_compile_options(cavern_warnings INTERFACE -Werror)
endif()
if(CAVERN_SANITIZE)
  add_compile_options(-fsanitize=${CAVERN_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${CAVERN_SANITIZE})
endif()
# Interval arithmetic needs the compiler to respect rounding-mode changes.
# Never enable fast-math anywhere: it breaks every rounding policy (FACTS.md).
function(cavern_interval_sources)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-frounding-math")
endfunction()

# Adds every folder that matches `pattern` (a glob of CMakeLists.txt files), in sorted order,
# except those named in CAVERN_SKIP.
function(cavern_add_subdirs pattern)
  file(GLOB _lists CONFIGURE_DEPENDS ${pattern})
  list(SORT _lists)
  foreach(_l IN LISTS _lists)
    get_filename_component(_d ${_l} DIRECTORY)
    get_filename_component(_n ${_d} NAME)
    if(NOT _n IN_LIST CAVERN_SKIP)
      add_subdirectory(${_d})
    endif()
  endforeach()
endfunction()
