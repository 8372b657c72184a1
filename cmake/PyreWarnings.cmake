add_library(pyre_warnings INTERFACE)
target_compile_options(pyre_warnings INTERFACE
  -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local> -Wnon-virtual-dtor -Wcast-align
  -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion -Wformat=2)

option(PYRE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(PYRE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
                      -fsanitize-ignorelist=${CMAKE_CURRENT_LIST_DIR}/sanitize-ignorelist.txt)
  add_link_options(-fsanitize=address,undefined)
  # pyre's own heap tuning (huge-page heap, prefaulting, uninitialised vectors) falls
  # back to plain allocation, so that the sanitizer sees every buffer as allocated.
  add_compile_definitions(PYRE_PLAIN_MALLOC)
endif()
