#include "health/health_check.h"

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <future>
#include <vector>

#include "pointcull_internal/tsan_handoff.h"

namespace pointcull::health {

Serving CheckHealth(const std::string& address, const std::string& service,
                    std::chrono::milliseconds timeout) {
  return CheckHealth(address, service, ProbeTls{}, timeout);
}

Serving CheckHealth(const std::string& address, const std::string& service, const ProbeTls& tls,
                    std::chrono::milliseconds timeout) {
  if (service.size() > 127) return Serving::kUnknown;  // one-byte varint length below
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!tls.root_certs.empty()) {
    grpc::SslCredentialsOptions o;
    o.pem_root_certs = tls.root_certs;
    o.pem_cert_chain = tls.cert_chain;
    o.pem_private_key = tls.private_key;
    credentials = grpc::SslCredentials(o);
  }
  auto channel = grpc::CreateChannel(address, credentials);
  grpc::GenericStub stub(channel);
  // HealthCheckRequest { string service = 1; }
  std::string request;
  request.push_back(0x0A);
  request.push_back(static_cast<char>(service.size()));
  request += service;
  grpc::Slice slice(request);
  grpc::ByteBuffer request_buffer(&slice, 1);
  grpc::ByteBuffer response_buffer;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + timeout);
  std::promise<grpc::Status> done;
  // gRPC calls the callback on one of its threads, after UnaryCall took the promise: an order
  // kept inside its (uninstrumented) library, stated for ThreadSanitizer (tsan_handoff.h).
  detail::TsanHandoff(&done);
  stub.UnaryCall(&context, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request_buffer,
                 &response_buffer, [&done](grpc::Status s) {
                   detail::TsanTakeover(&done);
                   done.set_value(std::move(s));
                 });
  const grpc::Status status = done.get_future().get();
  if (!status.ok()) return Serving::kUnreachable;
  std::vector<grpc::Slice> slices;
  if (!response_buffer.Dump(&slices).ok()) return Serving::kUnknown;
  std::string bytes;
  for (const auto& s : slices) bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  // HealthCheckResponse { ServingStatus status = 1; }: an empty message means UNKNOWN (0).
  if (bytes.size() == 2 && bytes[0] == 0x08) return static_cast<Serving>(bytes[1]);
  return Serving::kUnknown;
}

}  // namespace pointcull::health
