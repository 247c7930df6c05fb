#include "tof/client/recording.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace tof::client {
namespace {

class RecordingTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("tof_recording_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const { return dir_ / name; }

  static tof::v1::StreamConfig Config() {
    tof::v1::StreamConfig c;
    c.mutable_sensor()->set_rows(8);
    c.mutable_sensor()->set_cols(4);
    c.mutable_sensor()->set_layout(tof::v1::SAMPLE_LAYOUT_FOUR_TAP);
    c.set_method(tof::v1::METHOD_MATRIX_PENCIL);
    c.set_max_paths(2);
    c.set_calibration_id("cal-1");
    return c;
  }
  static tof::v1::RawFrame Frame(std::uint64_t id, int floats) {
    tof::v1::RawFrame f;
    f.set_frame_id(id);
    f.set_capture_time_ns(1000 * id);
    f.mutable_samples()->set_dtype(tof::v1::DTYPE_FLOAT32);
    f.mutable_samples()->add_shape(floats);
    std::string bytes(4 * floats, '\0');
    for (int i = 0; i < 4 * floats; ++i) bytes[i] = static_cast<char>(id + i);
    f.mutable_samples()->set_data(bytes);
    return f;
  }
  void WriteFile(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
  }

  std::filesystem::path dir_;
};

TEST_F(RecordingTest, RoundTripsConfigAndFrames) {
  const std::string path = Path("rec.pb");
  {
    auto writer = RecordingWriter::Create(path, Config());
    ASSERT_TRUE(writer.ok()) << writer.status().ToString();
    for (std::uint64_t i = 0; i < 5; ++i) {
      ASSERT_TRUE((*writer)->Append(Frame(i, 128 + 50 * i)).ok());
    }
    EXPECT_EQ((*writer)->frames_written(), 5u);
    ASSERT_TRUE((*writer)->Close().ok());
  }
  auto reader = RecordingReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  EXPECT_EQ((*reader)->config().SerializeAsString(),
            Config().SerializeAsString());
  tof::v1::RawFrame frame;
  for (std::uint64_t i = 0; i < 5; ++i) {
    StatusOr<bool> got = (*reader)->Next(&frame);
    ASSERT_TRUE(got.ok()) << got.status().ToString();
    ASSERT_TRUE(*got);
    EXPECT_EQ(frame.SerializeAsString(),
              Frame(i, 128 + 50 * i).SerializeAsString());
  }
  StatusOr<bool> end = (*reader)->Next(&frame);
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(*end);
  EXPECT_EQ((*reader)->frames_read(), 5u);
}

TEST_F(RecordingTest, ConfigOnlyRecordingHasNoFrames) {
  const std::string path = Path("empty_stream.pb");
  auto writer = RecordingWriter::Create(path, Config());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Close().ok());
  EXPECT_FALSE((*writer)->Append(Frame(0, 4)).ok());  // closed
  auto reader = RecordingReader::Open(path);
  ASSERT_TRUE(reader.ok());
  tof::v1::RawFrame frame;
  EXPECT_FALSE(*(*reader)->Next(&frame));
}

TEST_F(RecordingTest, TruncatedFrameIsAnError) {
  const std::string path = Path("rec.pb");
  {
    auto writer = RecordingWriter::Create(path, Config());
    ASSERT_TRUE((*writer)->Append(Frame(0, 64)).ok());
    ASSERT_TRUE((*writer)->Append(Frame(1, 64)).ok());
    ASSERT_TRUE((*writer)->Close().ok());
  }
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size - 10);
  auto reader = RecordingReader::Open(path);
  ASSERT_TRUE(reader.ok());
  tof::v1::RawFrame frame;
  ASSERT_TRUE(*(*reader)->Next(&frame));
  StatusOr<bool> broken = (*reader)->Next(&frame);
  ASSERT_FALSE(broken.ok());
  EXPECT_NE(broken.status().message().find("message 2"), std::string::npos)
      << broken.status().message();
}

TEST_F(RecordingTest, RejectsFilesThatAreNotRecordings) {
  tof::v1::RawFrame frame;
  EXPECT_FALSE(RecordingReader::Open(Path("missing.pb")).ok());

  WriteFile(Path("empty.pb"), "");
  auto empty = RecordingReader::Open(Path("empty.pb"));
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("empty"), std::string::npos);

  // A size prefix claiming more than the limit (varint of 2^30).
  WriteFile(Path("huge.pb"), std::string("\x80\x80\x80\x80\x04", 5));
  auto huge = RecordingReader::Open(Path("huge.pb"));
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.status().message().find("limit"), std::string::npos)
      << huge.status().message();

  // Garbage bytes.
  WriteFile(Path("text.pb"), std::string("\x05hello", 6));
  EXPECT_FALSE(RecordingReader::Open(Path("text.pb")).ok());
}

TEST_F(RecordingTest, FirstMessageMustBeAConfig) {
  const std::string path = Path("frame_first.pb");
  {
    // Write a frame where the config should be: build a recording by hand.
    auto writer = RecordingWriter::Create(Path("tmp.pb"), Config());
    ASSERT_TRUE((*writer)->Append(Frame(0, 4)).ok());
    ASSERT_TRUE((*writer)->Close().ok());
    // Drop the config message: its size prefix is one byte (< 128 bytes).
    std::ifstream in(Path("tmp.pb"), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)),
                      std::istreambuf_iterator<char>());
    const auto config_size = static_cast<unsigned char>(bytes[0]);
    ASSERT_LT(config_size, 128);
    WriteFile(path, bytes.substr(1 + config_size));
  }
  auto reader = RecordingReader::Open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_NE(reader.status().message().find("not a StreamConfig"),
            std::string::npos);
}

TEST_F(RecordingTest, SecondConfigIsAnError) {
  const std::string path = Path("two_configs.pb");
  {
    auto writer = RecordingWriter::Create(path, Config());
    ASSERT_TRUE((*writer)->Close().ok());
  }
  // Append the same config message again.
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)),
                    std::istreambuf_iterator<char>());
  in.close();
  WriteFile(path, bytes + bytes);
  auto reader = RecordingReader::Open(path);
  ASSERT_TRUE(reader.ok());
  tof::v1::RawFrame frame;
  StatusOr<bool> got = (*reader)->Next(&frame);
  ASSERT_FALSE(got.ok());
  EXPECT_NE(got.status().message().find("second StreamConfig"),
            std::string::npos);
}

}  // namespace
}  // namespace tof::client
