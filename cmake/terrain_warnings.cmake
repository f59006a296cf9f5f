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
if(TERRAIN_SANITIZE)
  target_compile_options(terrain_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(terrain_warnings INTERFACE -fsanitize=address,undefined)
endif()
