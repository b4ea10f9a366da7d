# A robot program built against an installed lean SDK (no PCL, no VTK): find_package(PointCull)
# with CMAKE_PREFIX_PATH at the install prefix. Built and run by tests/integration/lean_sdk_test.sh.
cmake_minimum_required(VERSION 3.25)
project(PointCullLeanSmoke LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(PointCull REQUIRED)
add_executable(lean_smoke lean_smoke.cc)
target_link_libraries(lean_smoke PRIVATE pointcull::client_sdk)
