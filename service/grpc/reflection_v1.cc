#include "grpc/reflection_v1.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <set>

namespace pointcull::service {
namespace {

namespace v1 = grpc::reflection::v1;
using google::protobuf::DescriptorPool;
using google::protobuf::FieldDescriptor;
using google::protobuf::FileDescriptor;

void SetError(v1::ServerReflectionResponse& response, grpc::StatusCode code, const std::string& message) {
  v1::ErrorResponse* e = response.mutable_error_response();
  e->set_error_code(static_cast<int>(code));
  e->set_error_message(message);
}

// A file and, depth first, the files it imports that this stream has not been sent yet (a client
// keeps what it was given; gRPC's own reflection does the same).
void AddFileAndDependencies(const FileDescriptor* file, std::set<std::string>& sent,
                            v1::FileDescriptorResponse& out) {
  if (file == nullptr || !sent.insert(file->name()).second) return;
  google::protobuf::FileDescriptorProto proto;
  file->CopyTo(&proto);
  out.add_file_descriptor_proto(proto.SerializeAsString());
  for (int i = 0; i < file->dependency_count(); ++i) AddFileAndDependencies(file->dependency(i), sent, out);
}

}  // namespace

grpc::Status ReflectionV1Service::ServerReflectionInfo(
    grpc::ServerContext* /*context*/,
    grpc::ServerReaderWriter<v1::ServerReflectionResponse, v1::ServerReflectionRequest>* stream) {
  const DescriptorPool* pool = DescriptorPool::generated_pool();
  std::set<std::string> sent;
  v1::ServerReflectionRequest request;
  while (stream->Read(&request)) {
    v1::ServerReflectionResponse response;
    response.set_valid_host(request.host());
    *response.mutable_original_request() = request;
    switch (request.message_request_case()) {
      case v1::ServerReflectionRequest::kListServices:
        for (const std::string& name : services_) response.mutable_list_services_response()->add_service()->set_name(name);
        break;
      case v1::ServerReflectionRequest::kFileByFilename: {
        const FileDescriptor* file = pool->FindFileByName(request.file_by_filename());
        if (file == nullptr) {
          SetError(response, grpc::StatusCode::NOT_FOUND, "file not found: " + request.file_by_filename());
        } else {
          AddFileAndDependencies(file, sent, *response.mutable_file_descriptor_response());
        }
        break;
      }
      case v1::ServerReflectionRequest::kFileContainingSymbol: {
        const FileDescriptor* file = pool->FindFileContainingSymbol(request.file_containing_symbol());
        if (file == nullptr) {
          SetError(response, grpc::StatusCode::NOT_FOUND, "symbol not found: " + request.file_containing_symbol());
        } else {
          AddFileAndDependencies(file, sent, *response.mutable_file_descriptor_response());
        }
        break;
      }
      case v1::ServerReflectionRequest::kFileContainingExtension: {
        const v1::ExtensionRequest& ext = request.file_containing_extension();
        const auto* type = pool->FindMessageTypeByName(ext.containing_type());
        const FieldDescriptor* field =
            type == nullptr ? nullptr : pool->FindExtensionByNumber(type, ext.extension_number());
        if (field == nullptr) {
          SetError(response, grpc::StatusCode::NOT_FOUND,
                   "extension not found: " + ext.containing_type() + " " + std::to_string(ext.extension_number()));
        } else {
          AddFileAndDependencies(field->file(), sent, *response.mutable_file_descriptor_response());
        }
        break;
      }
      case v1::ServerReflectionRequest::kAllExtensionNumbersOfType: {
        const auto* type = pool->FindMessageTypeByName(request.all_extension_numbers_of_type());
        if (type == nullptr) {
          SetError(response, grpc::StatusCode::NOT_FOUND, "type not found: " + request.all_extension_numbers_of_type());
        } else {
          std::vector<const FieldDescriptor*> extensions;
          pool->FindAllExtensions(type, &extensions);
          v1::ExtensionNumberResponse* numbers = response.mutable_all_extension_numbers_response();
          numbers->set_base_type_name(type->full_name());
          for (const FieldDescriptor* f : extensions) numbers->add_extension_number(f->number());
        }
        break;
      }
      case v1::ServerReflectionRequest::MESSAGE_REQUEST_NOT_SET:
        SetError(response, grpc::StatusCode::INVALID_ARGUMENT, "empty ServerReflectionRequest");
        break;
    }
    if (!stream->Write(response)) break;
  }
  return grpc::Status::OK;
}

}  // namespace pointcull::service
