#ifndef POINTCULL_FRAME_STAMP_H_
#define POINTCULL_FRAME_STAMP_H_

/// \file
/// Where and when a frame was taken, as the robot's own tools name it: the sensor's capture time
/// (a ROS header's stamp) and its frame in the robot's transform tree (the header's frame_id). A
/// frame submitted with a stamp gets it back on its result, so the robot can look up the transform
/// the objects' boxes are to be read in. C++17, header-only.

#include <chrono>
#include <cstddef>
#include <string>

namespace pointcull {

struct FrameStamp {
  /// When the sensor captured the frame; the clock's epoch means "not given".
  std::chrono::system_clock::time_point capture_time{};
  /// The sensor's frame id, at most kMaxFrameIdBytes bytes.
  std::string frame_id;
};

/// Longest frame id the wire carries (longer ones are refused, by the SDK and by the server).
inline constexpr std::size_t kMaxFrameIdBytes = 256;

}  // namespace pointcull

#endif  // POINTCULL_FRAME_STAMP_H_
