# A robot integration built against the *installed* SDK:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/opt/pointcull && cmake --build build
cmake_minimum_required(VERSION 3.25)
project(pointcull_robot_example LANGUAGES CXX)
find_package(PointCull 0.2 REQUIRED)  # 0.x: the same minor only (README, "Versions")
add_executable(robot_cull robot_cull.cc)
# client_sdk: wire + cull + session. pcd (PCD files, through PCL's IO and so VTK) is opt-in: this
# example reads its frames from files; a robot that takes frames from its driver leaves it out.
target_link_libraries(robot_cull PRIVATE pointcull::client_sdk pointcull::pcd)
