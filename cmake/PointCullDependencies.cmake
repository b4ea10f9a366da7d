# The seven fixed dependencies, all from Debian 12 packages (scripts/install-deps.sh installs them).
# The lean robot SDK (POINTCULL_BUILD_SERVER=OFF) looks only for what it compiles against.
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The payload CRC-32 (zlib1g-dev; gRPC, protobuf and PCL already depend on zlib), and the
# simulator's PNG images.
find_package(ZLIB 1.2.9 REQUIRED)  # crc32_z
if(POINTCULL_WITH_SESSION)
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  find_program(POINTCULL_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
else()
  message(STATUS "PointCull SDK without the session (POINTCULL_WITH_SESSION=OFF): wire and cull only, no gRPC")
endif()
if(POINTCULL_WITH_DRACO)
  find_package(draco CONFIG REQUIRED)
else()
  message(STATUS "PointCull SDK without Draco (POINTCULL_WITH_DRACO=OFF): the draco codec answers codec_mismatch")
endif()
if(POINTCULL_WITH_PCL)
  # PCL is large: ask only for the modules we compile against (the SDK: common, io, octree).
  if(POINTCULL_BUILD_SERVER)
    find_package(PCL 1.12 REQUIRED COMPONENTS common io octree filters sample_consensus segmentation
                 search kdtree features)
  else()
    find_package(PCL 1.12 REQUIRED COMPONENTS common io octree)
  endif()
else()
  message(STATUS "PointCull SDK without PCL (POINTCULL_WITH_PCL=OFF): the pcl_octree codec answers "
                 "codec_mismatch; pointcull::pcd (PCD files) and pointcull/pcl_adapter.h are not built or installed")
endif()
if(POINTCULL_BUILD_SERVER)
  # Robot token digests and session-id MACs (libssl-dev, which gRPC already needs).
  find_package(OpenSSL REQUIRED COMPONENTS Crypto)
  find_package(prometheus-cpp CONFIG REQUIRED)
  find_package(LibSVM REQUIRED)
endif()
