# Cross-compiling the robot SDK for 64-bit ARM robots (Jetson, Raspberry Pi 4/5) with Debian's
# crossbuild-essential-arm64; programs run here under qemu-user-static. Header-only dependencies
# (Eigen) come from the build machine; libraries only from the arm64 tree.
#   cmake -S . -B build-arm64 --toolchain cmake/aarch64-linux-gnu.cmake -DPOINTCULL_BUILD_SERVER=OFF ...
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
find_program(POINTCULL_QEMU_AARCH64 qemu-aarch64-static)
if(POINTCULL_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR "${POINTCULL_QEMU_AARCH64};-L;/usr/aarch64-linux-gnu")
endif()
