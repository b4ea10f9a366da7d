// The test binaries' main: the decoder launcher starts before GoogleTest or any server in a test
// starts a thread, as in pointcull-server, so Draco and PCL octree helpers fork from it.
#include <gtest/gtest.h>

#include <cstdio>

#include "decode/decode_sandbox.h"

int main(int argc, char** argv) {
  if (pointcull::Status launcher = pointcull::sandbox::StartDecoderLauncher(); !launcher.ok()) {
    std::fprintf(stderr, "tests: %s\n", launcher.message().c_str());
    return 1;
  }
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
