#include "delimited_messages.h"

#include <google/protobuf/io/coded_stream.h>

namespace tof::fuzz {

std::vector<std::string_view> SplitDelimited(std::string_view bytes,
                                             std::size_t max_message_bytes,
                                             bool* complete) {
  std::vector<std::string_view> messages;
  google::protobuf::io::CodedInputStream in(
      reinterpret_cast<const std::uint8_t*>(bytes.data()),
      static_cast<int>(bytes.size()));
  *complete = true;
  while (in.CurrentPosition() < static_cast<int>(bytes.size())) {
    std::uint32_t size = 0;
    if (!in.ReadVarint32(&size) || size > max_message_bytes ||
        size > bytes.size() - static_cast<std::size_t>(in.CurrentPosition())) {
      *complete = false;
      break;
    }
    messages.push_back(bytes.substr(in.CurrentPosition(), size));
    if (!in.Skip(static_cast<int>(size))) {
      *complete = false;
      break;
    }
  }
  return messages;
}

}  // namespace tof::fuzz
