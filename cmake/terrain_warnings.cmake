# One INTERFACE target carries the project's warning and sanitizer flags; every first-party
# target links it PRIVATE.
add_library(terrain_warnings INTERFACE)
add_library(terrain::warnings ALIAS terrain_warnings)
target_compile_options(terrain_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
  # g++ 12 warns falsely on std::string concatenation at -O2 (GCC bug 105329).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(TERRAIN_WERROR)
  target_compile_options(terrain_warnings INTERFACE -Werror)
endif()
# Sanitizers reach every target (third-party code included) through the global flags, so that a
# static library and the executable linking it agree.
if(TERRAIN_SANITIZE OR TERRAIN_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TERRAIN_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(TERRAIN_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
