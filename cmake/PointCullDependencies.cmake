# The seven fixed dependencies, all from Debian 12 packages (scripts/install-deps.sh installs them).
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
# Robot token digests and session-id MACs (libssl-dev, which gRPC already needs).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(draco CONFIG REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(LibSVM REQUIRED)
# The simulator's PNG images (zlib1g-dev; gRPC and PCL already depend on zlib).
find_package(ZLIB REQUIRED)
# PCL is large: ask only for the modules we compile against.
find_package(PCL 1.12 REQUIRED COMPONENTS common io octree filters sample_consensus segmentation
             search kdtree features)
find_program(POINTCULL_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
