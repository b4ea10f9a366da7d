# The SDK's Python module `pointcull` (pybind11 + numpy; Debian's pybind11-dev, python3-numpy).
# Built against Debian's own Python (/usr/bin/python3, where python3-numpy is), importable from the
# build tree (build/python) and installed with the sdk component under lib/python3/dist-packages.
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "PointCull: no pybind11 (pybind11-dev): the Python module is not built")
  return()
endif()
add_library(pointcull_python MODULE pointcull_module.cc)
target_link_libraries(pointcull_python PRIVATE pybind11::module
  pointcull::client_sdk pointcull_warnings)
pybind11_extension(pointcull_python)
pybind11_strip(pointcull_python)
set_target_properties(pointcull_python PROPERTIES
  OUTPUT_NAME pointcull
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python"
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  INSTALL_RPATH "$ORIGIN/../..")
install(TARGETS pointcull_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages COMPONENT sdk)
set(POINTCULL_PYTHON_MODULE_DIR "${PROJECT_BINARY_DIR}/python" PARENT_SCOPE)
