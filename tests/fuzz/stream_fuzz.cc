// libFuzzer: the stream handler's message sequence. One real pointcull GrpcServer runs in this
// process on loopback (ASan and UBSan see the reactor, the validation and the pipeline); each input
// becomes one robot stream: a sequence of SessionStart / Frame / empty messages with fuzzed fields
// (ids, thresholds, voxel sizes, SDK versions, acknowledged sequences, NaN planes, sequences,
// codecs, capture times, entropies, payloads that are fuzzed bytes or a valid voxel frame with
// fuzzed damage), then a half-close or a cancel. The server counts metrics as in production. The stream must end within its
// deadline with a status the protocol names; a hang (DEADLINE_EXCEEDED) or INTERNAL traps, and
// the server must answer a fresh stream afterwards.
#include <fuzzer/FuzzedDataProvider.h>
#include <grpcpp/grpcpp.h>

#include <google/protobuf/stubs/logging.h>
#include <prometheus/registry.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"
#include "pointcull/v1/classifier.grpc.pb.h"
#include "grpc/grpc_server.h"
#include "metrics/server_metrics.h"
#include "server_config.h"

namespace {

namespace v1 = pointcull::v1;

struct Fixture {
  Fixture() {
    // Fuzzed strings are often not UTF-8: protobuf logs each one (and the server refuses the
    // message); the log would be most of the run's time.
    google::protobuf::SetLogHandler([](google::protobuf::LogLevel, const char*, int, const std::string&) {});
    pointcull::service::ServerConfig c;
    c.listen_address = "127.0.0.1:0";
    c.metrics_listen.clear();
    c.worker_threads = 1;
    c.max_in_flight_frames = 4;
    c.max_points_per_frame = 20000;
    c.max_message_bytes = 1 << 20;
    c.max_sessions_per_robot = 64;
    c.max_frames_per_second = 0;  // the fuzzer's bursts should reach the pipeline
    c.codecs = {pointcull::Codec::kVoxel, pointcull::Codec::kRaw};  // Draco/PCL have their own targets
    auto started = pointcull::service::GrpcServer::Start(c, &metrics);
    if (!started.ok()) __builtin_trap();
    server = std::move(started).value();
    stub = v1::ClassifierService::NewStub(grpc::CreateChannel("127.0.0.1:" + std::to_string(server->port()),
                                                              grpc::InsecureChannelCredentials()));
    pointcull::PointCloud cloud;
    for (int i = 0; i < 300; ++i) {
      cloud.points.push_back({0.01F * static_cast<float>(i % 20), 0.01F * static_cast<float>(i / 20), 1.2F,
                              static_cast<std::uint8_t>(i), 80, 200, 255});
    }
    cloud.width = static_cast<std::uint32_t>(cloud.points.size());
    valid_frame = *pointcull::EncodePayload(cloud, pointcull::EncodeOptions{});
  }
  pointcull::service::ServerMetrics metrics{std::make_shared<prometheus::Registry>()};  // outlives the server
  std::unique_ptr<pointcull::service::GrpcServer> server;
  std::unique_ptr<v1::ClassifierService::Stub> stub;
  std::vector<std::uint8_t> valid_frame;
};

Fixture& F() {
  static Fixture* fixture = [] {
    auto* f = new Fixture();  // the server outlives every input...
    // ...and stops before the runtime libraries' own teardown (OpenMP asserted that no thread of
    // its pool was still running when the workers outlived main).
    std::atexit([] { F().server.reset(); });
    return f;
  }();
  return *fixture;
}

v1::StreamRequest MakeStart(FuzzedDataProvider& in) {
  v1::StreamRequest r;
  v1::SessionStart* s = r.mutable_start();
  s->set_robot_id(in.ConsumeBool() ? "robot-" + std::to_string(in.ConsumeIntegral<std::uint8_t>())
                                   : in.ConsumeRandomLengthString(140));
  switch (in.ConsumeIntegralInRange(0, 2)) {
    case 0: break;  // new session
    case 1: s->set_session_id(in.ConsumeRandomLengthString(40)); break;
    default: s->set_session_id(std::string(32, "0123456789abcdef"[in.ConsumeIntegralInRange(0, 15)])); break;
  }
  s->set_entropy_threshold(in.ConsumeBool() ? in.ConsumeFloatingPointInRange(0.0, 0.2) : in.ConsumeFloatingPoint<double>());
  const int codecs = in.ConsumeIntegralInRange(0, 3);
  for (int i = 0; i < codecs; ++i) s->add_supported_codecs(static_cast<v1::Codec>(in.ConsumeIntegralInRange(0, 6)));
  s->set_last_acknowledged_sequence(in.ConsumeIntegral<std::uint64_t>());
  if (in.ConsumeBool()) {
    s->mutable_culling()->set_voxel_size_m(in.ConsumeBool() ? in.ConsumeFloatingPointInRange(0.0, 0.06)
                                                            : in.ConsumeFloatingPoint<double>());
  }
  if (in.ConsumeBool()) s->set_sdk_version(in.ConsumeRandomLengthString(24));
  return r;
}

v1::StreamRequest MakeFrame(FuzzedDataProvider& in, std::uint64_t& sequence) {
  v1::StreamRequest r;
  v1::Frame* f = r.mutable_frame();
  sequence = in.ConsumeBool() ? sequence + 1 : in.ConsumeIntegral<std::uint64_t>();
  f->set_sequence(sequence);
  std::string payload;
  if (in.ConsumeBool()) {
    const auto& valid = F().valid_frame;
    payload.assign(valid.begin(), valid.end());
    const int damage = in.ConsumeIntegralInRange(0, 3);
    for (int d = 0; d < damage && !payload.empty(); ++d) {
      payload[in.ConsumeIntegralInRange<std::size_t>(0, payload.size() - 1)] = static_cast<char>(in.ConsumeIntegral<std::uint8_t>());
    }
    if (in.ConsumeBool()) payload.resize(in.ConsumeIntegralInRange<std::size_t>(0, payload.size()));
    f->set_codec(v1::CODEC_VOXEL);
    f->set_point_count(in.ConsumeBool() ? 300 : in.ConsumeIntegral<std::uint32_t>());
  } else {
    payload = in.ConsumeRandomLengthString(4096);
    f->set_codec(static_cast<v1::Codec>(in.ConsumeIntegralInRange(0, 6)));
    f->set_point_count(in.ConsumeIntegral<std::uint32_t>());
  }
  f->set_payload(payload);
  if (in.ConsumeBool()) {
    v1::Plane* p = f->mutable_support_plane();
    p->set_a(in.ConsumeFloatingPoint<float>());
    p->set_b(in.ConsumeFloatingPoint<float>());
    p->set_c(in.ConsumeFloatingPoint<float>());
    p->set_d(in.ConsumeFloatingPoint<float>());
  }
  if (in.ConsumeBool()) {
    f->mutable_capture_time()->set_seconds(in.ConsumeIntegral<std::int64_t>());
    f->mutable_capture_time()->set_nanos(in.ConsumeIntegral<std::int32_t>());
  }
  f->set_scene_entropy(in.ConsumeFloatingPoint<double>());
  f->set_forced(in.ConsumeBool());
  return r;
}

bool Expected(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
    case grpc::StatusCode::CANCELLED:
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::PERMISSION_DENIED:
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::OUT_OF_RANGE:
      return true;
    default:
      return false;  // DEADLINE_EXCEEDED is a hang, INTERNAL a bug, UNAVAILABLE a dead server
  }
}

}  // namespace

// OpenSSL (session-id MACs) keeps lazily allocated global and per-thread state that it does not
// free before LeakSanitizer's exit check, once the server's threads are gone; not ours to free.
extern "C" const char* __lsan_default_suppressions() { return "leak:libcrypto.so\n"; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  Fixture& fixture = F();
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  auto stream = fixture.stub->Stream(&context);
  std::thread reader([&] {
    v1::StreamResponse response;
    while (stream->Read(&response)) {
    }
  });
  std::uint64_t sequence = 0;
  const int messages = in.ConsumeIntegralInRange(0, 12);
  bool cancelled = false;
  for (int m = 0; m < messages && !cancelled; ++m) {
    switch (in.ConsumeIntegralInRange(0, 5)) {
      case 0:
      case 1: stream->Write(MakeStart(in)); break;
      case 2:
      case 3: stream->Write(MakeFrame(in, sequence)); break;
      case 4: stream->Write(v1::StreamRequest{}); break;  // no kind set
      default:
        context.TryCancel();
        cancelled = true;
        break;
    }
  }
  if (!cancelled) stream->WritesDone();
  reader.join();
  const grpc::Status status = stream->Finish();
  if (!cancelled && !Expected(status.error_code())) {
    fprintf(stderr, "stream ended %d: %s\n", static_cast<int>(status.error_code()), status.error_message().c_str());
    __builtin_trap();
  }
  return 0;
}
