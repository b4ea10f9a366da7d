# A robot integration built against the *installed* SDK:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/opt/pointcull && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(pointcull_robot_example LANGUAGES CXX)
find_package(PointCull 0.1 REQUIRED)
add_executable(robot_cull robot_cull.cc)
target_link_libraries(robot_cull PRIVATE pointcull::client_sdk)
