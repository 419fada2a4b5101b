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
# Never -ffast-math anywhere: it breaks every rounding policy (FACTS.md).
function(cavern_interval_sources)
  set_source_files_properties(${ARGN} PROPERTIES COMPILE_OPTIONS "-frounding-math")
endfunction()
