#include "tof/io/npy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

namespace tof::io {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("tof_io_test_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// A .npy file by hand, as numpy writes it (version 1.0).
std::vector<std::byte> HandMade(const std::string& dict,
                                std::size_t data_bytes,
                                int major = 1) {
  std::string header = dict;
  const std::size_t prefix = major == 1 ? 10 : 12;
  while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::vector<std::byte> out(prefix + header.size() + data_bytes);
  std::memcpy(out.data(), "\x93NUMPY", 6);
  out[6] = std::byte(major);
  out[7] = std::byte(0);
  for (std::size_t i = 0; i < prefix - 8; ++i) {
    out[8 + i] = std::byte((header.size() >> (8 * i)) & 0xFF);
  }
  std::memcpy(out.data() + prefix, header.data(), header.size());
  for (std::size_t i = 0; i < data_bytes; ++i)
    out[prefix + header.size() + i] = std::byte(i);
  return out;
}

TEST(NpyTest, RoundTripsEveryDtype) {
  const std::vector<std::int64_t> shape = {2, 3};
  const std::vector<float> f32 = {1, -2, 3.5f, NAN, 0, 1e30f};
  const std::vector<double> f64 = {1e-300, -2, 3, 4, 5, 6};
  const std::vector<std::uint8_t> u8 = {0, 1, 2, 253, 254, 255};
  const std::vector<std::complex<double>> c128 = {
      {1, 2}, {-3, 4}, {0, 0}, {5, -6}, {7, 8}, {9, 10}};
  ASSERT_TRUE(WriteNpyFloat32(TempPath("f32.npy"), shape, f32).ok());
  ASSERT_TRUE(WriteNpyFloat64(TempPath("f64.npy"), shape, f64).ok());
  ASSERT_TRUE(WriteNpyUint8(TempPath("u8.npy"), shape, u8).ok());
  ASSERT_TRUE(WriteNpyComplex128(TempPath("c128.npy"), shape, c128).ok());

  auto a = ReadNpy(TempPath("f32.npy"));
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->dtype, NpyDtype::kFloat32);
  EXPECT_EQ(a->shape, shape);
  auto v = a->view<float>();
  ASSERT_EQ(v.size(), 6u);
  EXPECT_EQ(v[2], 3.5f);
  EXPECT_TRUE(std::isnan(v[3]));
  EXPECT_EQ(v[5], 1e30f);

  auto b = ReadNpy(TempPath("f64.npy"));
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->view<double>()[0], 1e-300);
  auto c = ReadNpy(TempPath("u8.npy"));
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->dtype, NpyDtype::kUint8);
  EXPECT_EQ(c->view<std::uint8_t>()[5], 255);
  auto d = ReadNpy(TempPath("c128.npy"));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->view<std::complex<double>>()[3], std::complex<double>(5, -6));
}

TEST(NpyTest, HeaderIsWhatNumpyExpects) {
  const std::vector<std::int64_t> shape = {4};
  const std::vector<float> values = {1, 2, 3, 4};
  auto bytes =
      SerializeNpy(NpyDtype::kFloat32, shape, std::as_bytes(std::span(values)));
  ASSERT_TRUE(bytes.ok());
  const std::string text(reinterpret_cast<const char*>(bytes->data()),
                         bytes->size());
  EXPECT_EQ(text.substr(1, 5), "NUMPY");
  EXPECT_NE(
      text.find("{'descr': '<f4', 'fortran_order': False, 'shape': (4,), }"),
      std::string::npos);
  const std::size_t header_len =
      std::to_integer<std::size_t>((*bytes)[8]) |
      (std::to_integer<std::size_t>((*bytes)[9]) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);  // data aligned
  EXPECT_EQ(text[10 + header_len - 1], '\n');
  EXPECT_EQ(bytes->size(), 10 + header_len + 16);
}

TEST(NpyTest, ParsesVersion2AndScalars) {
  auto v2 = ParseNpy(HandMade(
      "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 1), }", 16, 2));
  ASSERT_TRUE(v2.ok()) << v2.status().ToString();
  EXPECT_EQ(v2->shape, (std::vector<std::int64_t>{2, 1}));
  auto scalar = ParseNpy(
      HandMade("{'descr': '<f8', 'fortran_order': False, 'shape': (), }", 8));
  ASSERT_TRUE(scalar.ok()) << scalar.status().ToString();
  EXPECT_EQ(scalar->element_count(), 1);
  auto empty = ParseNpy(HandMade(
      "{'descr': '|u1', 'fortran_order': False, 'shape': (0, 5), }", 0));
  ASSERT_TRUE(empty.ok()) << empty.status().ToString();
  EXPECT_EQ(empty->element_count(), 0);
}

void ExpectError(const StatusOr<NpyArray>& result, const std::string& needle) {
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(result.status().message().find(needle), std::string::npos)
      << result.status().message();
}

TEST(NpyTest, RejectsBadFilesWithNamedReasons) {
  std::vector<std::byte> junk(64, std::byte{'x'});
  ExpectError(ParseNpy(junk), "magic");
  ExpectError(
      ParseNpy(HandMade(
          "{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", 8)),
      "big-endian");
  ExpectError(
      ParseNpy(HandMade(
          "{'descr': '<i4', 'fortran_order': False, 'shape': (2,), }", 8)),
      "'<i4'");
  ExpectError(
      ParseNpy(HandMade(
          "{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", 8)),
      "Fortran");
  ExpectError(
      ParseNpy(HandMade(
          "{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }", 8)),
      "truncated");
  ExpectError(
      ParseNpy(HandMade(
          "{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", 8)),
      "trailing");
  ExpectError(ParseNpy(HandMade("{'descr': '<f4', 'shape': (1,), }", 4)),
              "fortran_order");
  ExpectError(
      ParseNpy(HandMade(
          "{'descr': '<f4', 'fortran_order': False, 'shape': (-1,), }", 4)),
      "negative");
  auto bad_version =
      HandMade("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", 4);
  bad_version[6] = std::byte{9};
  ExpectError(ParseNpy(bad_version), "version 9.0");
  ExpectError(ReadNpy(TempPath("does_not_exist.npy")), "cannot open");
}

TEST(NpyTest, WriteRejectsSizeMismatch) {
  const std::vector<std::int64_t> shape = {3};
  const std::vector<float> values = {1, 2};
  Status s = WriteNpyFloat32(TempPath("bad.npy"), shape, values);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("does not match shape (3,)"), std::string::npos)
      << s.message();
  EXPECT_FALSE(
      WriteNpyFloat32("/nonexistent-dir/x.npy", {}, std::vector<float>{1})
          .ok());
}

TEST(NpyTest, ConvertsToFloat64) {
  NpyArray a;
  a.dtype = NpyDtype::kUint8;
  a.shape = {3};
  a.bytes = {std::byte{1}, std::byte{2}, std::byte{200}};
  auto d = NpyToFloat64(a);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ((*d)[2], 200.0);
  a.dtype = NpyDtype::kComplex128;
  EXPECT_FALSE(NpyToFloat64(a).ok());
}

}  // namespace
}  // namespace tof::io

namespace tof::io {
namespace {

TEST(NpyTest, StreamedHeaderPlusDataEqualsSerializedArray) {
  const std::vector<std::int64_t> shape = {2, 3};
  const std::vector<float> values = {1, 2, 3, 4, 5, 6};
  auto whole =
      SerializeNpy(NpyDtype::kFloat32, shape, std::as_bytes(std::span(values)));
  auto header = NpyHeader(NpyDtype::kFloat32, shape);
  ASSERT_TRUE(whole.ok() && header.ok());
  std::vector<std::byte> streamed = *header;
  const auto data = std::as_bytes(std::span(values));
  streamed.insert(streamed.end(), data.begin(), data.end());
  EXPECT_EQ(streamed, *whole);
  EXPECT_FALSE(
      NpyHeader(NpyDtype::kFloat32, std::vector<std::int64_t>{-1}).ok());
}

}  // namespace
}  // namespace tof::io
