#ifndef POINTCULL_TESTS_FUZZ_START_DECODER_LAUNCHER_H_
#define POINTCULL_TESTS_FUZZ_START_DECODER_LAUNCHER_H_

// Included by the fuzz targets whose payloads can reach Draco or PCL: their helpers fork from the
// decoder launcher, as in pointcull-server, started here before libFuzzer's threads (a fork of the
// fuzzer itself, with its corpus, cost more than the decodes did).

#include <cstdio>
#include <cstdlib>

#include "decode/decode_sandbox.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (pointcull::Status launcher = pointcull::sandbox::StartDecoderLauncher(); !launcher.ok()) {
    std::fprintf(stderr, "fuzz: %s\n", launcher.message().c_str());
    std::abort();
  }
  return 0;
}

#endif  // POINTCULL_TESTS_FUZZ_START_DECODER_LAUNCHER_H_
