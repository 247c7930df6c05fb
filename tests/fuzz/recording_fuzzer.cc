// Fuzz target recording: a recording file as `tof-client replay` reads it.
//
// Input: the file's bytes (length-delimited tof.v1.ReconstructRequest
// messages), written to a temporary file; client::RecordingReader::Open,
// wire::StreamSettingsFromProto on the recorded config (as replay checks
// it), then RecordingReader::Next until the end or an error, each frame
// checked against the recorded geometry with wire::RawFrameFromProto (what
// the server will do with it).

#include <unistd.h>

#include <string>

#include "fuzz_input.h"
#include "tof/client/recording.h"
#include "tof/wire/raw_frame_codec.h"
#include "tof/wire/stream_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  static tof::fuzz::InputFile file("recording", "");
  const std::string& path = file.Write(data, size);
  tof::StatusOr<std::unique_ptr<tof::client::RecordingReader>> reader =
      tof::client::RecordingReader::Open(path);
  if (!reader.ok()) return 0;
  tof::StatusOr<tof::wire::StreamSettings> settings =
      tof::wire::StreamSettingsFromProto((*reader)->config());
  tof::v1::RawFrame frame;
  while (true) {
    tof::StatusOr<bool> next = (*reader)->Next(&frame);
    if (!next.ok() || !*next) break;
    if (settings.ok()) {
      (void)tof::wire::RawFrameFromProto(frame, settings->geometry);
    }
  }
  return 0;
}
