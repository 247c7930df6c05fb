#pragma once
// Recordings of raw sensor streams: a file of tof.v1.ReconstructRequest
// messages in protobuf's length-delimited format (each message prefixed by
// its size as a varint, google/protobuf/util/delimited_message_util.h).
// The first message holds the StreamConfig, every later one a RawFrame -
// exactly the request sequence of a Reconstruct stream, so a capture
// gateway can replay a file without understanding it.

#include <google/protobuf/io/zero_copy_stream_impl.h>

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"

namespace tof::client {

// Largest message accepted when reading (a frame of 2048 x 2048 subpixels
// with four float32 taps is 64 MiB); larger size prefixes are rejected as
// corrupt rather than allocated.
inline constexpr std::int64_t kMaxRecordedMessageBytes = 256ll << 20;

class RecordingWriter final {
 public:
  // Creates (truncates) `path` and writes `config` as the first message.
  static StatusOr<std::unique_ptr<RecordingWriter>> Create(
      const std::string& path, const tof::v1::StreamConfig& config);

  // Appends one frame. Errors: I/O failure (names the file).
  Status Append(const tof::v1::RawFrame& frame);
  // Flushes and closes; further Appends fail. Errors on a failed flush.
  Status Close();
  std::uint64_t frames_written() const { return frames_; }

 private:
  explicit RecordingWriter(std::string path) : path_(std::move(path)) {}
  Status Write(const tof::v1::ReconstructRequest& request);
  std::string path_;
  std::ofstream out_;
  std::uint64_t frames_ = 0;
};

class RecordingReader final {
 public:
  // Opens `path` and reads the first message, which must be a StreamConfig.
  // Errors: missing file, empty file, truncated or corrupt first message, a
  // first message that is not a config.
  static StatusOr<std::unique_ptr<RecordingReader>> Open(
      const std::string& path);

  const tof::v1::StreamConfig& config() const { return config_; }

  // Reads the next frame into `frame`. Returns true on a frame, false at a
  // clean end of file. Errors: truncated or corrupt message, a second
  // config (message index in the error), an empty request.
  StatusOr<bool> Next(tof::v1::RawFrame* frame);
  std::uint64_t frames_read() const { return frames_; }

 private:
  explicit RecordingReader(std::string path) : path_(std::move(path)) {}
  std::string path_;
  std::ifstream in_;
  std::unique_ptr<google::protobuf::io::IstreamInputStream> stream_;
  tof::v1::StreamConfig config_;
  std::uint64_t frames_ = 0;
};

}  // namespace tof::client
