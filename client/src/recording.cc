#include "tof/client/recording.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <cerrno>
#include <cstring>

namespace tof::client {
namespace {

using google::protobuf::io::CodedInputStream;
using tof::v1::ReconstructRequest;

// Reads one size-prefixed message. Returns false at a clean end of file
// (no byte of a next message), an error on a truncated or corrupt message.
StatusOr<bool> ReadDelimited(google::protobuf::io::ZeroCopyInputStream* in,
                             ReconstructRequest* message,
                             const std::string& path,
                             std::uint64_t index) {
  CodedInputStream coded(in);
  std::uint32_t size = 0;
  if (!coded.ReadVarint32(&size)) {
    // ReadVarint32 fails both at EOF and on a broken varint; EOF leaves
    // nothing consumed.
    if (coded.CurrentPosition() == 0) return false;
    return InvalidArgument(path + ": message " + std::to_string(index) +
                           " has a truncated size prefix");
  }
  if (static_cast<std::int64_t>(size) > kMaxRecordedMessageBytes) {
    return InvalidArgument(path + ": message " + std::to_string(index) +
                           " claims " + std::to_string(size) +
                           " bytes, more than the limit of " +
                           std::to_string(kMaxRecordedMessageBytes));
  }
  coded.SetTotalBytesLimit(static_cast<int>(kMaxRecordedMessageBytes) + 16);
  const CodedInputStream::Limit limit = coded.PushLimit(static_cast<int>(size));
  if (!message->ParseFromCodedStream(&coded) ||
      !coded.ConsumedEntireMessage() || coded.BytesUntilLimit() != 0) {
    return InvalidArgument(path + ": message " + std::to_string(index) + " (" +
                           std::to_string(size) +
                           " bytes) is truncated or not a ReconstructRequest");
  }
  coded.PopLimit(limit);
  return true;
}

}  // namespace

StatusOr<std::unique_ptr<RecordingWriter>> RecordingWriter::Create(
    const std::string& path, const tof::v1::StreamConfig& config) {
  std::unique_ptr<RecordingWriter> writer(new RecordingWriter(path));
  writer->out_.open(path, std::ios::binary | std::ios::trunc);
  if (!writer->out_) {
    return InvalidArgument("cannot create recording '" + path +
                           "': " + std::strerror(errno));
  }
  ReconstructRequest request;
  *request.mutable_config() = config;
  TOF_RETURN_IF_ERROR(writer->Write(request));
  return writer;
}

Status RecordingWriter::Write(const ReconstructRequest& request) {
  if (!out_.is_open()) {
    return FailedPrecondition("recording '" + path_ + "' is closed");
  }
  if (!google::protobuf::util::SerializeDelimitedToOstream(request, &out_) ||
      !out_) {
    return Internal("writing recording '" + path_ +
                    "' failed: " + std::strerror(errno));
  }
  return Status::Ok();
}

Status RecordingWriter::Append(const tof::v1::RawFrame& frame) {
  ReconstructRequest request;
  *request.mutable_frame() = frame;
  TOF_RETURN_IF_ERROR(Write(request));
  ++frames_;
  return Status::Ok();
}

Status RecordingWriter::Close() {
  if (!out_.is_open()) return Status::Ok();
  out_.flush();
  const bool good = static_cast<bool>(out_);
  out_.close();
  if (!good) {
    return Internal("flushing recording '" + path_ +
                    "' failed: " + std::strerror(errno));
  }
  return Status::Ok();
}

StatusOr<std::unique_ptr<RecordingReader>> RecordingReader::Open(
    const std::string& path) {
  std::unique_ptr<RecordingReader> reader(new RecordingReader(path));
  reader->in_.open(path, std::ios::binary);
  if (!reader->in_) {
    return InvalidArgument("cannot open recording '" + path +
                           "': " + std::strerror(errno));
  }
  reader->stream_ =
      std::make_unique<google::protobuf::io::IstreamInputStream>(&reader->in_);
  ReconstructRequest first;
  StatusOr<bool> got = ReadDelimited(reader->stream_.get(), &first, path, 0);
  if (!got.ok()) return got.status();
  if (!*got) return InvalidArgument("recording '" + path + "' is empty");
  if (first.kind_case() != ReconstructRequest::kConfig) {
    return InvalidArgument("recording '" + path +
                           "': the first message is not a StreamConfig");
  }
  reader->config_ = std::move(*first.mutable_config());
  return reader;
}

StatusOr<bool> RecordingReader::Next(tof::v1::RawFrame* frame) {
  ReconstructRequest request;
  const std::uint64_t index = frames_ + 1;
  StatusOr<bool> got = ReadDelimited(stream_.get(), &request, path_, index);
  if (!got.ok() || !*got) return got;
  switch (request.kind_case()) {
    case ReconstructRequest::kFrame:
      *frame = std::move(*request.mutable_frame());
      ++frames_;
      return true;
    case ReconstructRequest::kConfig:
      return InvalidArgument(path_ + ": message " + std::to_string(index) +
                             " is a second StreamConfig");
    default:
      return InvalidArgument(path_ + ": message " + std::to_string(index) +
                             " is an empty ReconstructRequest");
  }
}

}  // namespace tof::client
