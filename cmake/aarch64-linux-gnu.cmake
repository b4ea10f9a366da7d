# Cross-compiling the robot SDK for 64-bit ARM robots (Jetson, Raspberry Pi 4/5) with Debian's
# crossbuild-essential-arm64; programs run here under qemu-user-static. Header-only dependencies
# (Eigen) come from the build machine; libraries only from the arm64 trees: the cross toolchain's
# (/usr/aarch64-linux-gnu) and Debian's multiarch one (/usr/lib/aarch64-linux-gnu), where
# `dpkg --add-architecture arm64` + `apt-get install libgrpc++-dev:arm64 libprotobuf-dev:arm64
# libdraco-dev:arm64` put the session's and Draco's libraries beside the build machine's.
#   cmake -S . -B build-arm64 --toolchain cmake/aarch64-linux-gnu.cmake -DPOINTCULL_BUILD_SERVER=OFF ...
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /)
# gRPC's package config finds re2 through pkg-config and OpenSSL by its own search: both must see
# the arm64 tree only, or the build machine's x86-64 libraries end up on the link line.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
set(OPENSSL_ROOT_DIR /usr/lib/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# Programs run under qemu with one C library only. With Debian's multiarch arm64 libraries
# installed (libgrpc++-dev:arm64 brings libc6:arm64) they must use that libc and its loader:
# `-L /usr/aarch64-linux-gnu` would start the cross toolchain's loader (glibc 2.36-8cross1) and
# load the multiarch libraries' libc (2.36-9+deb12uN) beside it, and grpc_init() then spins for
# ever inside ld.so. Without multiarch, the cross toolchain's tree is the only one there is.
find_program(POINTCULL_QEMU_AARCH64 qemu-aarch64-static)
if(POINTCULL_QEMU_AARCH64)
  if(EXISTS /lib/ld-linux-aarch64.so.1 AND EXISTS /usr/lib/aarch64-linux-gnu/libgomp.so.1)
    set(CMAKE_CROSSCOMPILING_EMULATOR "${POINTCULL_QEMU_AARCH64}")
  else()
    set(CMAKE_CROSSCOMPILING_EMULATOR "${POINTCULL_QEMU_AARCH64};-L;/usr/aarch64-linux-gnu")
  endif()
endif()
