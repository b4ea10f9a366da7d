# FindLibSVM: libsvm ships neither a CMake config nor a pkg-config file on Debian.
# Defines LibSVM::LibSVM and LibSVM_FOUND, LibSVM_INCLUDE_DIR, LibSVM_LIBRARY, LibSVM_VERSION.
find_path(LibSVM_INCLUDE_DIR NAMES svm.h PATH_SUFFIXES libsvm)
find_library(LibSVM_LIBRARY NAMES svm)

if(LibSVM_INCLUDE_DIR AND EXISTS "${LibSVM_INCLUDE_DIR}/svm.h")
  file(STRINGS "${LibSVM_INCLUDE_DIR}/svm.h" _libsvm_version_line REGEX "^#define LIBSVM_VERSION [0-9]+")
  string(REGEX REPLACE "^#define LIBSVM_VERSION ([0-9]+).*" "\\1" LibSVM_VERSION "${_libsvm_version_line}")
endif()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(LibSVM
  REQUIRED_VARS LibSVM_LIBRARY LibSVM_INCLUDE_DIR
  VERSION_VAR LibSVM_VERSION)

if(LibSVM_FOUND AND NOT TARGET LibSVM::LibSVM)
  add_library(LibSVM::LibSVM UNKNOWN IMPORTED)
  set_target_properties(LibSVM::LibSVM PROPERTIES
    IMPORTED_LOCATION "${LibSVM_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LibSVM_INCLUDE_DIR}")
endif()
mark_as_advanced(LibSVM_INCLUDE_DIR LibSVM_LIBRARY)
