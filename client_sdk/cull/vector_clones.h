#ifndef POINTCULL_CLIENT_SDK_CULL_VECTOR_CLONES_H_
#define POINTCULL_CLIENT_SDK_CULL_VECTOR_CLONES_H_

// POINTCULL_VECTOR_CLONES before a hot function makes GCC build it twice on x86-64, for the
// baseline (SSE2) and for AVX2, and pick one when the library loads (an ifunc): x86 robots and
// servers get three-operand and eight-lane code without a build for their CPU, and the library
// still runs on any x86-64. Both versions compute the same bits (no FMA is enabled, and
// -ffp-contract=off holds). Elsewhere (arm64: NEON is the baseline) it is empty, and so it is
// under ThreadSanitizer: the clones' resolvers run while the loader relocates, before TSan's
// runtime is up, and instrumented they crash the program before main.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__ELF__) && !defined(__SANITIZE_THREAD__)
#define POINTCULL_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define POINTCULL_VECTOR_CLONES
#endif

#endif  // POINTCULL_CLIENT_SDK_CULL_VECTOR_CLONES_H_
