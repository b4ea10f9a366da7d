#include "support/test_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "support/test_deadlines.h"

namespace pointcull::testing {

int FreeLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(addr);
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
    if (fd >= 0) close(fd);
    throw std::runtime_error("no free loopback port");
  }
  close(fd);
  return ntohs(addr.sin_port);
}

service::ServerConfig TestServer::DefaultConfig() {
  service::ServerConfig c;
  c.listen_address = "127.0.0.1:0";
  c.metrics_listen.clear();
  c.worker_threads = 2;
  c.shutdown_grace_seconds = 1.0;
  c.replica_id = "test-replica";
  c.draco_timeout_ms = kTestDracoTimeoutMs;
  c.pcl_octree_timeout_ms = kTestPclOctreeTimeoutMs;
  c.queue_budget_ms = kTestQueueBudgetMs;
  c.max_waiting_frames = kTestMaxWaitingFrames;
  return c;
}

TestServer::TestServer(service::ServerConfig config, service::ServerMetrics* metrics) {
  auto started = service::GrpcServer::Start(config, metrics);
  if (!started.ok()) throw std::runtime_error(std::string(started.status().message()));
  server_ = std::move(started).value();
}

TestServer::~TestServer() {
  server_->Shutdown(std::chrono::milliseconds(500));
  server_->Wait();
}

std::unique_ptr<v1::ClassifierService::Stub> TestServer::NewStub() const {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  // A fresh channel per stub, so tests do not share connections.
  static std::atomic<int> next_channel{0};
  args.SetInt("pointcull.test.channel", next_channel++);
  return v1::ClassifierService::NewStub(
      grpc::CreateCustomChannel(address(), grpc::InsecureChannelCredentials(), args));
}

TestStream::TestStream(v1::ClassifierService::Stub& stub, const std::string& bearer_token) {
  context_.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  if (!bearer_token.empty()) context_.AddMetadata("authorization", "Bearer " + bearer_token);
  stream_ = stub.Stream(&context_);
}

TestStream::~TestStream() {
  if (!finished_) {
    context_.TryCancel();
    stream_->Finish();
  }
}

bool TestStream::ReadResult(v1::FrameResult* result) {
  v1::StreamResponse response;
  while (stream_->Read(&response)) {
    if (response.has_result()) {
      *result = response.result();
      return true;
    }
  }
  return false;
}

grpc::Status TestStream::Finish() {
  stream_->WritesDone();
  v1::StreamResponse ignored;
  while (stream_->Read(&ignored)) {
  }
  finished_ = true;
  return stream_->Finish();
}

bool TestStream::Start(const std::string& robot_id, v1::SessionAccepted* accepted) {
  v1::StreamRequest request;
  request.mutable_start()->set_robot_id(robot_id);
  if (!stream_->Write(request)) return false;
  v1::StreamResponse response;
  if (!stream_->Read(&response) || !response.has_accepted()) return false;
  if (accepted != nullptr) *accepted = response.accepted();
  return true;
}

v1::StreamRequest FrameRequest(std::uint64_t sequence, Codec codec, const std::vector<std::uint8_t>& payload,
                               std::uint32_t point_count, const std::optional<std::array<float, 4>>& support_plane) {
  v1::StreamRequest request;
  v1::Frame* f = request.mutable_frame();
  f->set_sequence(sequence);
  f->set_codec(static_cast<v1::Codec>(codec));
  f->set_payload(payload.data(), payload.size());
  f->set_point_count(point_count);
  if (support_plane) {
    v1::Plane* p = f->mutable_support_plane();
    p->set_a((*support_plane)[0]);
    p->set_b((*support_plane)[1]);
    p->set_c((*support_plane)[2]);
    p->set_d((*support_plane)[3]);
  }
  return request;
}

bool TestStream::SendFrame(std::uint64_t sequence, Codec codec,
                           const std::vector<std::uint8_t>& payload, std::uint32_t point_count,
                           const std::optional<std::array<float, 4>>& support_plane) {
  return stream_->Write(FrameRequest(sequence, codec, payload, point_count, support_plane));
}

bool AdmittedWithin(v1::ClassifierService::Stub& stub, const std::string& robot, std::chrono::milliseconds within) {
  const auto until = std::chrono::steady_clock::now() + within;
  do {
    TestStream s(stub);
    if (s.Start(robot)) return s.Finish().ok();
    s.Finish();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } while (std::chrono::steady_clock::now() < until);
  return false;
}

}  // namespace pointcull::testing
