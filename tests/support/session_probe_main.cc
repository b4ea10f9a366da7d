// A robot program reduced to what a cross build must prove: this build's session (gRPC, protobuf,
// the codecs) streams a frame to a real pointcull-server and gets every frame answered. The arm64
// cross build runs it under qemu against the x86-64 server on loopback
// (tests/integration/cross_arm64_test.sh), which is a robot talking to its cloud.
//   pointcull_session_probe HOST:PORT CODEC FRAME.f32 [FRAMES]
// FRAME.f32 is pointcull_payload_parity's frame (N x 6 float32: x y z r g b). Prints one line per
// result and a summary; exits 0 only when every frame was answered, none with an error, with the
// stamp it was sent with, and at least one object labelled.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <string>

#include "pointcull/codec.h"
#include "pointcull/session.h"

int main(int argc, char** argv) {
  using namespace pointcull;
  if (argc != 4 && argc != 5) {
    std::fprintf(stderr, "usage: pointcull_session_probe HOST:PORT CODEC FRAME.f32 [FRAMES]\n");
    return 2;
  }
  const auto codec = ParseCodec(argv[2]);
  if (!codec.ok()) {
    std::fprintf(stderr, "%s\n", codec.status().ToString().c_str());
    return 2;
  }
  const int frames = argc == 5 ? std::atoi(argv[4]) : 5;
  PointCloud cloud;
  std::ifstream in(argv[3], std::ios::binary);
  for (float v[6]; in.read(reinterpret_cast<char*>(v), sizeof v);) {
    cloud.points.push_back(PointXYZRGB{v[0], v[1], v[2], static_cast<std::uint8_t>(v[3]),
                                       static_cast<std::uint8_t>(v[4]), static_cast<std::uint8_t>(v[5]), 255});
  }
  if (cloud.empty() || frames < 1) {
    std::fprintf(stderr, "%s: no points (or FRAMES < 1)\n", argv[3]);
    return 2;
  }

  SessionOptions options;
  options.target = argv[1];
  options.robot_id = "probe-robot";
  options.culler.policy.mode = CullMode::kSendAll;
  options.culler.encode.codec = *codec;
  auto session = Session::Start(options);
  if (!session.ok()) {
    std::fprintf(stderr, "session: %s\n", session.status().ToString().c_str());
    return 1;
  }
  std::mutex mu;
  int answered_ok = 0, errors = 0, labelled = 0, wrong_stamp = 0;
  (*session)->OnResult([&](const FrameResultInfo& r) {
    std::lock_guard<std::mutex> lock(mu);
    std::printf("frame %llu: %zu objects%s%s, %u points decoded, frame_id %s\n",
                static_cast<unsigned long long>(r.sequence), r.objects.size(),
                r.error.ok() ? "" : ", error ", r.error.ok() ? "" : r.error.ToString().c_str(),
                r.decoded_points, r.stamp.frame_id.c_str());
    if (!r.error.ok()) ++errors;
    else ++answered_ok;
    if (!r.objects.empty()) ++labelled;
    if (r.stamp.frame_id != "probe_frame_" + std::to_string(r.sequence)) ++wrong_stamp;
  });
  (*session)->OnError([](const SessionError& e) { std::fprintf(stderr, "stream: %s\n", e.ToString().c_str()); });
  for (int i = 1; i <= frames; ++i) {
    FrameStamp stamp;
    stamp.capture_time = std::chrono::system_clock::now();
    stamp.frame_id = "probe_frame_" + std::to_string(i);
    (*session)->Submit(cloud, stamp);
  }
  const bool flushed = (*session)->Flush(std::chrono::seconds(60));
  (*session)->Stop();
  const SessionCounters c = (*session)->counters();
  std::lock_guard<std::mutex> lock(mu);
  std::printf("codec %s: captured %llu, acknowledged %llu, lost %llu, ok %d, errors %d, labelled %d, "
              "wrong stamps %d\n",
              CodecName(*codec), static_cast<unsigned long long>(c.captured),
              static_cast<unsigned long long>(c.acknowledged), static_cast<unsigned long long>(c.lost),
              answered_ok, errors, labelled, wrong_stamp);
  const bool good = flushed && answered_ok == frames && errors == 0 && wrong_stamp == 0 && labelled > 0 &&
                    c.lost == 0;
  if (good) std::printf("session probe: clean\n");
  return good ? 0 : 1;
}
