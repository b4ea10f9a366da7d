// The test binaries' main: the decoder launcher starts before GoogleTest or any server in a test
// starts a thread, as in pointcull-server, so Draco and PCL octree helpers fork from it.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "decode/decode_sandbox.h"
#include "support/test_deadlines.h"

int main(int argc, char** argv) {
  // Every pointcull-server process a test starts inherits it (a flag wins: overload tests pass
  // their own --queue-budget-ms).
  setenv("POINTCULL_QUEUE_BUDGET_MS", std::to_string(pointcull::testing::kTestQueueBudgetMs).c_str(), 0);
  setenv("POINTCULL_MAX_WAITING_FRAMES", std::to_string(pointcull::testing::kTestMaxWaitingFrames).c_str(), 0);
  if (pointcull::Status launcher = pointcull::sandbox::StartDecoderLauncher(); !launcher.ok()) {
    std::fprintf(stderr, "tests: %s\n", launcher.message().c_str());
    return 1;
  }
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
