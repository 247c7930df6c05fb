#include "tof/server/raw_messages.h"

namespace tof::server {

std::string ParseRequest(grpc::ByteBuffer* bytes,
                         std::string_view type_name,
                         google::protobuf::Message* message) {
  const std::size_t size = bytes->Length();
  if (grpc::SerializationTraits<google::protobuf::Message>::Deserialize(bytes,
                                                                        message)
          .ok()) {
    return "";
  }
  message->Clear();
  return "request: " + std::to_string(size) +
         " bytes that do not parse as a tof.v1." + std::string(type_name);
}

grpc::Status SerializeResponse(const google::protobuf::Message& message,
                               grpc::ByteBuffer* bytes) {
  bool own_buffer = false;
  return grpc::SerializationTraits<google::protobuf::Message>::Serialize(
      message, bytes, &own_buffer);
}

}  // namespace tof::server
