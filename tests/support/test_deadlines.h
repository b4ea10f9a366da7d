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

/// The queue budget of servers in tests that are not about overload (production: 40 ms). Two
/// cores running tests side by side, or a sanitizer's 10x, keep a frame waiting for a worker
/// longer than that without the replica being overloaded in any sense a test is about; those
/// tests would get FRAME_ERROR_OVERLOADED where they check labels. Overload tests set their own.
inline constexpr std::uint32_t kTestQueueBudgetMs = 600000;
/// And the bound of frames waiting (production: 64 per worker, at least 256): tests start fifty
/// sessions that each send a burst at once.
inline constexpr std::uint32_t kTestMaxWaitingFrames = 1000000;

}  // namespace pointcull::testing

#endif  // POINTCULL_TESTS_SUPPORT_TEST_DEADLINES_H_
