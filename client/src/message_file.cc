#include "tof/client/message_file.h"

#include <google/protobuf/util/json_util.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "tof/client/channel.h"

namespace tof::client {

bool IsJsonPath(const std::string& path) { return path.ends_with(".json"); }

Status ReadMessageFile(const std::string& path,
                       google::protobuf::Message* message) {
  StatusOr<std::string> contents = ReadFileToString(path);
  if (!contents.ok()) return contents.status();
  message->Clear();
  if (IsJsonPath(path)) {
    google::protobuf::util::JsonParseOptions options;
    options.ignore_unknown_fields = false;
    const auto status = google::protobuf::util::JsonStringToMessage(
        *contents, message, options);
    if (!status.ok()) {
      return InvalidArgument("'" + path + "' is not a JSON " +
                             message->GetTypeName() + ": " +
                             std::string(status.message()));
    }
    return Status::Ok();
  }
  if (!message->ParseFromString(*contents)) {
    return InvalidArgument("'" + path + "' is not a binary " +
                           message->GetTypeName() +
                           " (name JSON files *.json)");
  }
  return Status::Ok();
}

std::string MessageToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  std::string out;
  // Printing a well-formed message cannot fail.
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

Status WriteMessageFile(const std::string& path,
                        const google::protobuf::Message& message) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    return InvalidArgument("cannot create '" + path +
                           "': " + std::strerror(errno));
  }
  if (IsJsonPath(path)) {
    out << MessageToJson(message);
  } else if (!message.SerializeToOstream(&out)) {
    return Internal("serialising " + message.GetTypeName() + " to '" + path +
                    "' failed");
  }
  out.flush();
  if (!out) {
    return Internal("writing '" + path + "' failed: " + std::strerror(errno));
  }
  return Status::Ok();
}

}  // namespace tof::client
