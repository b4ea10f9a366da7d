#ifndef POINTCULL_TESTS_SUPPORT_TEST_DEADLINES_H_
#define POINTCULL_TESTS_SUPPORT_TEST_DEADLINES_H_

// The Draco and PCL octree decoders' deadlines for tests that check what is decoded rather than the
// production deadlines (250 ms, 2 s): a loaded machine (CI beside two fuzzers) once took a real VGA
// Draco frame past 250 ms, and the sanitized build decodes ~10x slower. Tests of a deadline itself
// set their own.

#include <cstdint>

namespace pointcull::testing {

inline constexpr std::uint32_t kTestDracoTimeoutMs = 5000;
inline constexpr std::uint32_t kTestPclOctreeTimeoutMs = 20000;

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_TEST_DEADLINES_H_
