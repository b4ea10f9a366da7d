// gRPC server reflection v1 on the real server: what grpcurl and newer clients ask first.
#include <google/protobuf/descriptor.pb.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "support/test_server.h"

namespace pointcull::testing {
namespace {

namespace rv1 = grpc::reflection::v1;

class ReflectionTest : public ::testing::Test {
 protected:
  TestServer server_;
  std::unique_ptr<rv1::ServerReflection::Stub> stub_ = rv1::ServerReflection::NewStub(
      grpc::CreateChannel(server_.address(), grpc::InsecureChannelCredentials()));

  std::vector<rv1::ServerReflectionResponse> Ask(const std::vector<rv1::ServerReflectionRequest>& requests) {
    grpc::ClientContext context;
    auto stream = stub_->ServerReflectionInfo(&context);
    std::vector<rv1::ServerReflectionResponse> responses;
    for (const auto& r : requests) {
      EXPECT_TRUE(stream->Write(r));
      rv1::ServerReflectionResponse response;
      EXPECT_TRUE(stream->Read(&response));
      responses.push_back(response);
    }
    stream->WritesDone();
    EXPECT_TRUE(stream->Finish().ok());
    return responses;
  }
};

TEST_F(ReflectionTest, ListsTheServicesAndDescribesTheClassifierService) {
  rv1::ServerReflectionRequest list;
  list.set_list_services("");
  rv1::ServerReflectionRequest symbol;
  symbol.set_file_containing_symbol("pointcull.v1.ClassifierService");
  rv1::ServerReflectionRequest method;
  method.set_file_containing_symbol("pointcull.v1.ClassifierService.Stream");
  const auto responses = Ask({list, symbol, method});
  ASSERT_EQ(responses.size(), 3U);

  std::vector<std::string> services;
  for (const auto& s : responses[0].list_services_response().service()) services.push_back(s.name());
  for (const char* expected : {"pointcull.v1.ClassifierService", "grpc.health.v1.Health",
                               "grpc.reflection.v1.ServerReflection", "grpc.reflection.v1alpha.ServerReflection"}) {
    EXPECT_NE(std::find(services.begin(), services.end(), expected), services.end()) << expected;
  }

  ASSERT_TRUE(responses[1].has_file_descriptor_response()) << responses[1].error_response().error_message();
  ASSERT_GE(responses[1].file_descriptor_response().file_descriptor_proto_size(), 1);
  google::protobuf::FileDescriptorProto file;
  ASSERT_TRUE(file.ParseFromString(responses[1].file_descriptor_response().file_descriptor_proto(0)));
  EXPECT_EQ(file.name(), "pointcull/v1/classifier.proto");
  EXPECT_EQ(file.package(), "pointcull.v1");
  bool has_service = false;
  for (const auto& s : file.service()) has_service |= s.name() == "ClassifierService";
  EXPECT_TRUE(has_service);
  // The same file, already sent on this stream, is not sent again; a method still resolves.
  EXPECT_TRUE(responses[2].has_file_descriptor_response()) << responses[2].error_response().error_message();
  EXPECT_EQ(responses[2].file_descriptor_response().file_descriptor_proto_size(), 0);
}

TEST_F(ReflectionTest, AnUnknownSymbolIsNotFoundAndTheStreamGoesOn) {
  rv1::ServerReflectionRequest missing;
  missing.set_file_containing_symbol("no.such.Service");
  rv1::ServerReflectionRequest file;
  file.set_file_by_filename("pointcull/v1/classifier.proto");
  const auto responses = Ask({missing, file});
  ASSERT_EQ(responses.size(), 2U);
  ASSERT_TRUE(responses[0].has_error_response());
  EXPECT_EQ(responses[0].error_response().error_code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  EXPECT_EQ(responses[0].original_request().file_containing_symbol(), "no.such.Service");
  EXPECT_TRUE(responses[1].has_file_descriptor_response());
  EXPECT_GE(responses[1].file_descriptor_response().file_descriptor_proto_size(), 1);
}

}  // namespace
}  // namespace pointcull::testing
