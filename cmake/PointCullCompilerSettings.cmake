# Warnings, ccache and the project-wide compile flags, in one place.
find_program(POINTCULL_CCACHE ccache)
if(POINTCULL_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${POINTCULL_CCACHE}")
  message(STATUS "PointCull: compiling through ccache (${POINTCULL_CCACHE})")
endif()

# Applied to our own targets only (generated protobuf code and PCL templates are not ours to fix).
add_library(pointcull_warnings INTERFACE)
target_compile_options(pointcull_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(POINTCULL_WERROR)
  target_compile_options(pointcull_warnings INTERFACE -Werror)
endif()
