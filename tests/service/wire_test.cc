// Unit tests for tof_wire: array packing, stream configuration, raw frames,
// depth results and calibrations (round trips and every validation error).

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstring>
#include <functional>
#include <limits>
#include <string>

#include "service/bad_stream_configs.h"
#include "service/synthetic_frame.h"
#include "tof/path_count.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"
#include "tof/wire/depth_result_codec.h"
#include "tof/wire/enums.h"
#include "tof/wire/raw_frame_codec.h"
#include "tof/wire/stream_config.h"

namespace tof::wire {
namespace {

#define EXPECT_ERROR_HAS(expr, text)                                         \
  do {                                                                       \
    const ::tof::Status s_ = (expr);                                         \
    EXPECT_EQ(s_.code(), ::tof::StatusCode::kInvalidArgument)                \
        << s_.ToString();                                                    \
    EXPECT_NE(s_.message().find(text), std::string::npos)                    \
        << "message: " << s_.message() << "\nexpected to contain: " << text; \
  } while (0)

// ---------------------------------------------------------------- arrays

TEST(ArrayCodec, Float32RoundTripKeepsShapeAndLittleEndianBytes) {
  const std::vector<float> values = {1.0f, -2.5f, 3.25f, 0.0f, 1e-7f, 8.0f};
  v1::Array a;
  ASSERT_TRUE(PackFloat32(values, {2, 3}, &a).ok());
  EXPECT_EQ(a.dtype(), v1::DTYPE_FLOAT32);
  ASSERT_EQ(a.shape_size(), 2);
  EXPECT_EQ(a.shape(0), 2u);
  EXPECT_EQ(a.shape(1), 3u);
  ASSERT_EQ(a.data().size(), 24u);
  // 1.0f is 0x3f800000, little-endian on the wire.
  EXPECT_EQ(static_cast<unsigned char>(a.data()[3]), 0x3f);
  EXPECT_EQ(static_cast<unsigned char>(a.data()[2]), 0x80);
  StatusOr<TypedArray<float>> back = UnpackFloat32(a, "x", 2);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->values, values);
  EXPECT_EQ(back->shape, (Shape{2, 3}));
}

TEST(ArrayCodec, Float64AndUint8RoundTrip) {
  const std::vector<double> d = {1.0 / 3.0, -1e300, 42.0};
  v1::Array a;
  ASSERT_TRUE(PackFloat64(d, {3}, &a).ok());
  StatusOr<TypedArray<double>> back = UnpackFloat64(a, "d", 1);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->values, d);

  const std::vector<std::uint8_t> u = {0, 1, 255, 7};
  ASSERT_TRUE(PackUint8(u, {2, 2}, &a).ok());
  StatusOr<TypedArray<std::uint8_t>> ub = UnpackUint8(a, "u", 2);
  ASSERT_TRUE(ub.ok());
  EXPECT_EQ(ub->values, u);
}

TEST(ArrayCodec, PhasorVectorAndMatrixRoundTripRowMajor) {
  PhasorVector v(3);
  v << Complex(1, 2), Complex(-3, 0.5), Complex(0, -1);
  v1::Array a;
  PackPhasorVector(v, &a);
  EXPECT_EQ(a.dtype(), v1::DTYPE_COMPLEX128);
  EXPECT_EQ(a.data().size(), 48u);
  StatusOr<PhasorVector> vb = UnpackPhasorVector(a, "v", 3);
  ASSERT_TRUE(vb.ok());
  EXPECT_EQ(*vb, v);

  PhasorMatrix m(2, 3);
  m << Complex(1, 0), Complex(2, 0), Complex(3, 0), Complex(4, 0),
      Complex(5, 0), Complex(6, 1);
  PackPhasorMatrix(m, &a);
  // Row-major: the second element on the wire is m(0, 1) = 2.
  double second_real = 0;
  std::memcpy(&second_real, a.data().data() + 16, 8);
  EXPECT_EQ(second_real, 2.0);
  StatusOr<PhasorMatrix> mb = UnpackPhasorMatrix(a, "m", 2, 3);
  ASSERT_TRUE(mb.ok());
  EXPECT_EQ(*mb, m);
}

TEST(ArrayCodec, WrongDtypeIsNamed) {
  v1::Array a;
  ASSERT_TRUE(PackUint8(std::vector<std::uint8_t>{1, 2}, {2}, &a).ok());
  EXPECT_ERROR_HAS(UnpackFloat32(a, "frame.samples").status(),
                   "frame.samples: expected dtype FLOAT32, got UINT8");
  a.set_dtype(static_cast<v1::DType>(99));
  EXPECT_ERROR_HAS(UnpackFloat32(a, "f").status(), "got DType(99)");
}

TEST(ArrayCodec, WrongRankIsNamed) {
  v1::Array a;
  ASSERT_TRUE(PackFloat32(std::vector<float>(6), {6}, &a).ok());
  EXPECT_ERROR_HAS(UnpackFloat32(a, "q", 2).status(),
                   "q: expected rank 2, got rank 1");
}

TEST(ArrayCodec, ByteSizeMustMatchShapeExactly) {
  v1::Array a;
  ASSERT_TRUE(PackFloat32(std::vector<float>(6), {2, 3}, &a).ok());
  a.mutable_data()->pop_back();
  EXPECT_ERROR_HAS(UnpackFloat32(a, "z").status(),
                   "z: shape [2, 3] of FLOAT32 needs 24 bytes, got 23");
  a.mutable_data()->append(5, '\0');
  EXPECT_ERROR_HAS(UnpackFloat32(a, "z").status(), "got 28");
}

TEST(ArrayCodec, ShapeProductOverflowIsRejected) {
  v1::Array a;
  a.set_dtype(v1::DTYPE_FLOAT32);
  for (int i = 0; i < 3; ++i) a.add_shape(2'000'000'000ull);
  EXPECT_ERROR_HAS(UnpackFloat32(a, "big").status(), "big: shape");
  EXPECT_ERROR_HAS(UnpackFloat32(a, "big").status(), "overflows");
  // A dimension beyond int range is rejected even when the product is 0.
  v1::Array b;
  b.set_dtype(v1::DTYPE_FLOAT32);
  b.add_shape(0);
  b.add_shape(1ull << 40);
  EXPECT_ERROR_HAS(UnpackFloat32(b, "b").status(), "dimension 1");
}

TEST(ArrayCodec, PhasorShapeErrorsNameTheField) {
  PhasorVector v = PhasorVector::Zero(4);
  v1::Array a;
  PackPhasorVector(v, &a);
  EXPECT_ERROR_HAS(UnpackPhasorVector(a, "g", 16).status(),
                   "g: expected 16 entries, got 4");
  EXPECT_ERROR_HAS(UnpackPhasorMatrix(a, "m").status(),
                   "m: expected rank 2, got rank 1");
  PackPhasorMatrix(PhasorMatrix::Zero(2, 3), &a);
  EXPECT_ERROR_HAS(UnpackPhasorMatrix(a, "m", 3, 3).status(),
                   "m: expected shape [3, 3], got [2, 3]");
}

TEST(ArrayCodec, PackRejectsAShapeThatDoesNotDescribeTheValues) {
  v1::Array a;
  a.set_dtype(v1::DTYPE_UINT16);
  EXPECT_ERROR_HAS(PackFloat32(std::vector<float>(5), {2, 3}, &a),
                   "does not describe 5 elements");
  EXPECT_EQ(a.dtype(), v1::DTYPE_UINT16);  // untouched
}

TEST(ArrayCodec, AbsentArray) {
  v1::Array a;
  EXPECT_TRUE(IsAbsent(a));
  a.add_shape(0);
  EXPECT_FALSE(IsAbsent(a));
}

// ---------------------------------------------------------- stream config

using tof::testing::ValidConfig;

TEST(StreamConfig, MinimalConfigGetsTheDocumentedDefaults) {
  StatusOr<StreamSettings> s = StreamSettingsFromProto(ValidConfig());
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->pipeline.plan, FrequencyPlan::Default());
  EXPECT_EQ(s->pipeline.tile, MosaicTile::Default());
  EXPECT_EQ(s->pipeline.method, Method::kMatrixPencil);
  EXPECT_EQ(s->pipeline.max_paths, 2);
  EXPECT_EQ(s->pipeline.idft.lambda, 1000.0);
  EXPECT_EQ(s->pipeline.idft.min_separation_m, 1.0);
  EXPECT_EQ(s->pipeline.cadzow_iterations, 15);
  EXPECT_EQ(s->pipeline.matrix_pencil.path_count_threshold,
            kDefaultPathCountThreshold);
  EXPECT_EQ(s->geometry.rows, 8);
  EXPECT_EQ(s->geometry.cols, 12);
  EXPECT_EQ(s->macro_rows(), 2);
  EXPECT_EQ(s->macro_cols(), 3);
  EXPECT_FALSE(s->needs_calibration());
}

// The IDFT's default peak separation (1 m) does not bind the other methods,
// whose plans may have a shorter unambiguous range (0.75 m at 200 MHz).
TEST(StreamConfig,
     HighBaseFrequencyIsAcceptedWhereTheIdftSeparationDoesNotApply) {
  for (v1::Method method : {v1::METHOD_MATRIX_PENCIL, v1::METHOD_BASELINE}) {
    v1::StreamConfig config = ValidConfig();
    config.set_method(method);
    config.set_max_paths(1);
    config.mutable_frequency_plan()->set_base_frequency_hz(2e8);
    StatusOr<StreamSettings> s = StreamSettingsFromProto(config);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    EXPECT_NEAR(s->pipeline.plan.unambiguous_range_m(), 0.7495, 1e-3);
  }
}

TEST(StreamConfig, RoundTripThroughProtoPreservesEverything) {
  StreamSettings s;
  s.pipeline.plan = *FrequencyPlan::FirstHarmonics(8, 5e6);
  s.pipeline.tile = *MosaicTile::Create(2, 4, {8, 7, 6, 5, 4, 3, 2, 1});
  s.pipeline.method = Method::kIdft;
  s.pipeline.max_paths = 3;
  s.pipeline.refinements = {Refinement::kIrf, Refinement::kCadzow};
  s.pipeline.idft.lambda = 250;
  s.pipeline.idft.min_separation_m = 0.5;
  s.pipeline.cadzow_iterations = 7;
  s.pipeline.matrix_pencil.path_count_threshold = 0.1;
  s.geometry = {4, 8, SampleLayout::kDifferential, "cam-7"};
  s.calibration_id = "cam-7.lab_1";
  s.calibration_version = 4;
  s.max_in_flight = 3;
  const v1::StreamConfig proto = StreamSettingsToProto(s);
  StatusOr<StreamSettings> back = StreamSettingsFromProto(proto);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->pipeline.plan, s.pipeline.plan);
  EXPECT_EQ(back->pipeline.tile, s.pipeline.tile);
  EXPECT_EQ(back->pipeline.method, s.pipeline.method);
  EXPECT_EQ(back->pipeline.max_paths, 3);
  EXPECT_EQ(back->pipeline.refinements, s.pipeline.refinements);
  EXPECT_EQ(back->pipeline.idft.lambda, 250);
  EXPECT_EQ(back->pipeline.idft.min_separation_m, 0.5);
  EXPECT_EQ(back->pipeline.cadzow_iterations, 7);
  EXPECT_EQ(back->pipeline.matrix_pencil.path_count_threshold, 0.1);
  EXPECT_EQ(back->geometry.rows, 4);
  EXPECT_EQ(back->geometry.cols, 8);
  EXPECT_EQ(back->geometry.layout, SampleLayout::kDifferential);
  EXPECT_EQ(back->geometry.sensor_id, "cam-7");
  EXPECT_EQ(back->calibration_id, "cam-7.lab_1");
  EXPECT_EQ(back->calibration_version, 4u);
  EXPECT_EQ(back->max_in_flight, 3u);
  EXPECT_TRUE(back->needs_calibration());
}

// ------------------------------------------------- stream config: polish

v1::StreamConfig PolishConfig() {
  v1::StreamConfig c = ValidConfig();
  c.add_refinements(v1::REFINEMENT_POLISH);
  return c;
}

void ExpectSamePolishOptions(const PolishOptions& a, const PolishOptions& b) {
  EXPECT_EQ(a.amplitude_model, b.amplitude_model);
  EXPECT_EQ(a.max_iterations, b.max_iterations);
  EXPECT_EQ(a.depth_tolerance_m, b.depth_tolerance_m);
  EXPECT_EQ(a.initial_damping, b.initial_damping);
  EXPECT_EQ(a.residual_restarts, b.residual_restarts);
  EXPECT_EQ(a.restart_coherence, b.restart_coherence);
  EXPECT_EQ(a.depth_tolerance_sigma, b.depth_tolerance_sigma);
}

TEST(StreamConfig, AbsentPolishFieldsGiveTheLibraryDefaults) {
  // No polish message at all, and an empty one.
  for (bool empty_message : {false, true}) {
    v1::StreamConfig c = PolishConfig();
    if (empty_message) c.mutable_polish();
    StatusOr<StreamSettings> s = StreamSettingsFromProto(c);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    ExpectSamePolishOptions(s->pipeline.polish, PolishOptions{});
  }
  // Exactly the documented values.
  const PolishOptions defaults;
  EXPECT_EQ(defaults.max_iterations, 6);
  EXPECT_EQ(defaults.depth_tolerance_m, 1e-7);
  EXPECT_EQ(defaults.residual_restarts, 1);
  EXPECT_EQ(defaults.restart_coherence, 0.5);
  // An empty message is accepted without polish too (it sets nothing).
  v1::StreamConfig no_polish = ValidConfig();
  no_polish.mutable_polish();
  EXPECT_TRUE(StreamSettingsFromProto(no_polish).ok());
}

TEST(StreamConfig, PolishFieldsArriveInThePipelineConfig) {
  v1::StreamConfig c = PolishConfig();
  c.mutable_polish()->set_max_iterations(12);
  c.mutable_polish()->set_depth_tolerance_m(2.5e-6);
  c.mutable_polish()->set_residual_restarts(0);
  c.mutable_polish()->set_restart_coherence(0.0);
  c.mutable_polish()->set_depth_tolerance_sigma(0.05);
  StatusOr<StreamSettings> s = StreamSettingsFromProto(c);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->pipeline.polish.max_iterations, 12);
  EXPECT_EQ(s->pipeline.polish.depth_tolerance_m, 2.5e-6);
  EXPECT_EQ(s->pipeline.polish.residual_restarts, 0);
  EXPECT_EQ(s->pipeline.polish.restart_coherence, 0.0);
  EXPECT_EQ(s->pipeline.polish.depth_tolerance_sigma, 0.05);
  // Not exposed on the wire: left at the library's values.
  EXPECT_EQ(s->pipeline.polish.amplitude_model,
            PolishOptions{}.amplitude_model);
  EXPECT_EQ(s->pipeline.polish.initial_damping,
            PolishOptions{}.initial_damping);

  // One field alone changes only that field; the bounds are inclusive
  // where documented.
  v1::StreamConfig one = PolishConfig();
  one.mutable_polish()->set_residual_restarts(kMaxPolishRestarts);
  s = StreamSettingsFromProto(one);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  PolishOptions expected;
  expected.residual_restarts = kMaxPolishRestarts;
  ExpectSamePolishOptions(s->pipeline.polish, expected);

  one = PolishConfig();
  one.mutable_polish()->set_max_iterations(kMaxPolishIterations);
  one.mutable_polish()->set_depth_tolerance_m(0.0);
  one.mutable_polish()->set_restart_coherence(0.999);
  s = StreamSettingsFromProto(one);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->pipeline.polish.max_iterations, kMaxPolishIterations);
  EXPECT_EQ(s->pipeline.polish.depth_tolerance_m, 0.0);
  EXPECT_EQ(s->pipeline.polish.restart_coherence, 0.999);
  EXPECT_EQ(s->pipeline.polish.residual_restarts, 1);
}

TEST(StreamConfig, PolishSettingsRoundTrip) {
  StreamSettings s = *StreamSettingsFromProto(PolishConfig());
  s.pipeline.polish.max_iterations = 3;
  s.pipeline.polish.depth_tolerance_m = 1e-5;
  s.pipeline.polish.residual_restarts = 0;
  s.pipeline.polish.restart_coherence = 0.25;
  s.pipeline.polish.depth_tolerance_sigma = 0.0;
  const v1::StreamConfig proto = StreamSettingsToProto(s);
  ASSERT_TRUE(proto.has_polish());
  EXPECT_TRUE(proto.polish().has_max_iterations());
  EXPECT_TRUE(proto.polish().has_depth_tolerance_m());
  EXPECT_TRUE(proto.polish().has_residual_restarts());
  EXPECT_TRUE(proto.polish().has_restart_coherence());
  EXPECT_TRUE(proto.polish().has_depth_tolerance_sigma());
  StatusOr<StreamSettings> back = StreamSettingsFromProto(proto);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ExpectSamePolishOptions(back->pipeline.polish, s.pipeline.polish);
  EXPECT_EQ(back->pipeline.refinements, s.pipeline.refinements);

  // Without polish the settings are not written (they would be refused).
  StreamSettings plain = *StreamSettingsFromProto(ValidConfig());
  const v1::StreamConfig plain_proto = StreamSettingsToProto(plain);
  EXPECT_FALSE(plain_proto.has_polish());
  EXPECT_TRUE(StreamSettingsFromProto(plain_proto).ok());
}

class StreamConfigErrors
    : public ::testing::TestWithParam<tof::testing::BadStreamConfig> {};

TEST_P(StreamConfigErrors, NamesTheField) {
  v1::StreamConfig c = ValidConfig();
  GetParam().mutate(&c);
  StatusOr<StreamSettings> s = StreamSettingsFromProto(c);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find(GetParam().message), std::string::npos)
      << "message: " << s.status().message()
      << "\nexpected to contain: " << GetParam().message;
}

INSTANTIATE_TEST_SUITE_P(AllFields,
                         StreamConfigErrors,
                         ::testing::ValuesIn(tof::testing::kBadStreamConfigs),
                         [](const auto& info) { return info.param.name; });

TEST(StreamConfig, EnumConversionsRoundTrip) {
  for (Method m : {Method::kBaseline, Method::kIdft, Method::kMatrixPencil}) {
    EXPECT_EQ(*MethodFromProto(MethodToProto(m), "m"), m);
  }
  for (Refinement r : {Refinement::kIrf,
                       Refinement::kSelfCompensation,
                       Refinement::kPdfSelfCompensation,
                       Refinement::kCadzow,
                       Refinement::kPolish}) {
    EXPECT_EQ(*RefinementFromProto(RefinementToProto(r), "r"), r);
  }
  for (SampleLayout l : {SampleLayout::kFourTap, SampleLayout::kDifferential}) {
    EXPECT_EQ(*SampleLayoutFromProto(SampleLayoutToProto(l), "l"), l);
  }
}

// ------------------------------------------------------------- raw frames

TEST(RawFrameCodec, RoundTripIsZeroCopyAndExact) {
  const FrameGeometry g{8, 4, SampleLayout::kFourTap, ""};
  const std::vector<float> samples =
      testing::SyntheticSamples(8, 4, SampleLayout::kFourTap, [](int r, int c) {
        return std::vector<testing::ScenePath>{{1.0 + r + c, 10}};
      });
  RawFrameView view{8, 4, SampleLayout::kFourTap, samples};
  v1::RawFrame frame;
  ASSERT_TRUE(RawFrameToProto(view, 17, 123456789, &frame).ok());
  EXPECT_EQ(frame.frame_id(), 17u);
  EXPECT_EQ(frame.capture_time_ns(), 123456789);
  StatusOr<DecodedRawFrame> decoded = RawFrameFromProto(frame, g);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_TRUE(decoded->zero_copy());
  EXPECT_EQ(static_cast<const void*>(decoded->view().samples.data()),
            static_cast<const void*>(frame.samples().data().data()));
  EXPECT_EQ(decoded->view().rows, 8);
  EXPECT_EQ(decoded->view().cols, 4);
  EXPECT_EQ(decoded->frame_id(), 17u);
  ASSERT_EQ(decoded->view().samples.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    ASSERT_EQ(decoded->view().samples[i], samples[i]) << i;
  }
  // Moving the decoded frame keeps the view valid.
  DecodedRawFrame moved = std::move(decoded).value();
  EXPECT_EQ(moved.view().samples[5], samples[5]);
}

TEST(RawFrameCodec, MisalignedBytesAreCopied) {
  const FrameGeometry g{4, 4, SampleLayout::kDifferential, ""};
  std::vector<float> samples(32);
  for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = 0.5f * i;
  v1::RawFrame frame;
  ASSERT_TRUE(RawFrameToProto(
                  {4, 4, SampleLayout::kDifferential, samples}, 1, 0, &frame)
                  .ok());
  // Rebuild the bytes at an odd address inside a larger buffer.
  std::string backing(frame.samples().data().size() + 1, '\0');
  std::memcpy(backing.data() + 1,
              frame.samples().data().data(),
              frame.samples().data().size());
  v1::RawFrame odd = frame;
  odd.mutable_samples()->set_data(backing.substr(1));
  StatusOr<DecodedRawFrame> decoded = RawFrameFromProto(odd, g);
  ASSERT_TRUE(decoded.ok());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    ASSERT_EQ(decoded->view().samples[i], samples[i]);
  }
}

TEST(RawFrameCodec, Uint16CodesRoundTripZeroCopy) {
  const FrameGeometry g{4, 8, SampleLayout::kFourTap, ""};
  std::vector<std::uint16_t> codes(4 * 8 * 4);
  for (std::size_t i = 0; i < codes.size(); ++i) {
    codes[i] = static_cast<std::uint16_t>(i * 37 % 4096);
  }
  RawFrameView view{4, 8, SampleLayout::kFourTap, {}, codes};
  v1::RawFrame frame;
  ASSERT_TRUE(RawFrameToProto(view, 3, 0, &frame).ok());
  EXPECT_EQ(frame.samples().dtype(), v1::DTYPE_UINT16);
  EXPECT_EQ(frame.samples().data().size(), codes.size() * 2);
  StatusOr<DecodedRawFrame> decoded = RawFrameFromProto(frame, g);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_TRUE(decoded->zero_copy());
  EXPECT_TRUE(decoded->view().samples.empty());
  ASSERT_EQ(decoded->view().codes.size(), codes.size());
  for (std::size_t i = 0; i < codes.size(); ++i) {
    ASSERT_EQ(decoded->view().codes[i], codes[i]) << i;
  }
  // Codes are unsigned: the differential layout cannot carry them.
  const FrameGeometry differential{4, 8, SampleLayout::kDifferential, ""};
  ASSERT_TRUE(PackUint16(std::vector<std::uint16_t>(4 * 8 * 2),
                         {4, 8, 2},
                         frame.mutable_samples())
                  .ok());
  EXPECT_ERROR_HAS(RawFrameFromProto(frame, differential).status(),
                   "frame.samples: UINT16 codes need the FOUR_TAP layout");
  EXPECT_ERROR_HAS(
      RawFrameToProto({4,
                       8,
                       SampleLayout::kDifferential,
                       {},
                       std::span<const std::uint16_t>(codes).first(64)},
                      0,
                      0,
                      &frame),
      "four-tap");
}

TEST(RawFrameCodec, Int16DifferentialCodesRoundTripZeroCopy) {
  const FrameGeometry g{4, 8, SampleLayout::kDifferential, ""};
  std::vector<std::int16_t> codes(4 * 8 * 2);
  for (std::size_t i = 0; i < codes.size(); ++i) {
    codes[i] =
        static_cast<std::int16_t>(static_cast<int>(i * 37 % 4096) - 2048);
  }
  RawFrameView view{4, 8, SampleLayout::kDifferential, {}, {}, codes};
  v1::RawFrame frame;
  ASSERT_TRUE(RawFrameToProto(view, 3, 0, &frame).ok());
  EXPECT_EQ(frame.samples().dtype(), v1::DTYPE_INT16);
  EXPECT_EQ(frame.samples().data().size(), codes.size() * 2);
  StatusOr<DecodedRawFrame> decoded = RawFrameFromProto(frame, g);
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_TRUE(decoded->zero_copy());
  EXPECT_TRUE(decoded->view().samples.empty());
  EXPECT_TRUE(decoded->view().codes.empty());
  ASSERT_EQ(decoded->view().signed_codes.size(), codes.size());
  for (std::size_t i = 0; i < codes.size(); ++i) {
    ASSERT_EQ(decoded->view().signed_codes[i], codes[i]) << i;
  }
  // Signed codes are the differential readout: the four-tap layout cannot
  // carry them, and a view holds one kind of samples.
  const FrameGeometry four_tap{4, 8, SampleLayout::kFourTap, ""};
  ASSERT_TRUE(PackInt16(std::vector<std::int16_t>(4 * 8 * 4),
                        {4, 8, 4},
                        frame.mutable_samples())
                  .ok());
  EXPECT_ERROR_HAS(RawFrameFromProto(frame, four_tap).status(),
                   "frame.samples: INT16 codes need the DIFFERENTIAL layout");
  EXPECT_ERROR_HAS(RawFrameToProto({4,
                                    8,
                                    SampleLayout::kFourTap,
                                    {},
                                    {},
                                    std::span<const std::int16_t>(codes)},
                                   0,
                                   0,
                                   &frame),
                   "differential");
  const std::vector<float> floats(codes.size());
  EXPECT_ERROR_HAS(
      RawFrameToProto(
          {4, 8, SampleLayout::kDifferential, floats, {}, codes}, 0, 0, &frame),
      "more than one kind");
}

TEST(RawFrameCodec, ErrorsNameFrameSamples) {
  const FrameGeometry g{8, 8, SampleLayout::kFourTap, ""};
  v1::RawFrame frame;
  ASSERT_TRUE(PackUint8(std::vector<std::uint8_t>(8 * 8 * 4),
                        {8, 8, 4},
                        frame.mutable_samples())
                  .ok());
  EXPECT_ERROR_HAS(RawFrameFromProto(frame, g).status(),
                   "frame.samples: expected dtype FLOAT32 (or UINT16 / INT16 "
                   "ADC codes), got UINT8");
  ASSERT_TRUE(PackFloat32(std::vector<float>(8 * 8 * 2),
                          {8, 8, 2},
                          frame.mutable_samples())
                  .ok());
  EXPECT_ERROR_HAS(RawFrameFromProto(frame, g).status(),
                   "frame.samples: shape [8, 8, 2] != expected [8, 8, 4]");
  ASSERT_TRUE(
      PackFloat32(std::vector<float>(256), {256}, frame.mutable_samples())
          .ok());
  EXPECT_ERROR_HAS(RawFrameFromProto(frame, g).status(),
                   "frame.samples: expected rank 3, got rank 1");
  frame.clear_samples();
  EXPECT_ERROR_HAS(RawFrameFromProto(frame, g).status(),
                   "frame.samples: expected dtype FLOAT32 (or UINT16 / INT16 "
                   "ADC codes), got "
                   "UNSPECIFIED");
  EXPECT_ERROR_HAS(
      RawFrameToProto({8, 8, SampleLayout::kFourTap, std::span<const float>()},
                      0,
                      0,
                      &frame),
      "frame.samples");
}

// ---------------------------------------------------------- depth results

DepthMaps SampleMaps() {
  DepthMaps m;
  m.Resize(2, 3, 2);
  for (std::size_t i = 0; i < m.depth_m.size(); ++i) {
    m.depth_m[i] = i % 5 == 0 ? std::numeric_limits<float>::quiet_NaN()
                              : 0.25f * static_cast<float>(i);
    m.amplitude[i] = 1.0f + static_cast<float>(i);
  }
  for (std::size_t i = 0; i < m.path_count.size(); ++i) {
    m.path_count[i] = static_cast<std::uint8_t>(i % 3);
    m.residual[i] = 0.01f * static_cast<float>(i);
  }
  return m;
}

TEST(DepthResultCodec, RoundTrip) {
  const DepthMaps m = SampleMaps();
  v1::DepthResult r;
  r.set_frame_id(9);
  ASSERT_TRUE(DepthMapsToProto(m, &r).ok());
  EXPECT_EQ(r.frame_id(), 9u);
  EXPECT_EQ(r.depth_m().shape_size(), 3);
  EXPECT_EQ(r.depth_m().shape(0), 2u);
  EXPECT_EQ(r.path_count().dtype(), v1::DTYPE_UINT8);
  StatusOr<DepthMaps> back = DepthMapsFromProto(r);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->rows, 2);
  EXPECT_EQ(back->cols, 3);
  EXPECT_EQ(back->max_paths, 2);
  ASSERT_EQ(back->depth_m.size(), m.depth_m.size());
  for (std::size_t i = 0; i < m.depth_m.size(); ++i) {
    if (std::isnan(m.depth_m[i])) {
      EXPECT_TRUE(std::isnan(back->depth_m[i]));
    } else {
      EXPECT_EQ(back->depth_m[i], m.depth_m[i]);
    }
  }
  EXPECT_EQ(back->amplitude, m.amplitude);
  EXPECT_EQ(back->path_count, m.path_count);
  EXPECT_EQ(back->residual, m.residual);
}

TEST(DepthResultCodec, InconsistentArraysAreRejected) {
  v1::DepthResult r;
  ASSERT_TRUE(DepthMapsToProto(SampleMaps(), &r).ok());
  v1::DepthResult bad = r;
  // Same element count, different shape.
  ASSERT_TRUE(PackFloat32(std::vector<float>(2 * 2 * 3),
                          {2, 3, 2},
                          bad.mutable_amplitude())
                  .ok());
  EXPECT_ERROR_HAS(DepthMapsFromProto(bad).status(),
                   "result.amplitude: shape [2, 3, 2] != expected [2, 2, 3]");
  bad = r;
  ASSERT_TRUE(
      PackUint8(std::vector<std::uint8_t>(6), {3, 2}, bad.mutable_path_count())
          .ok());
  EXPECT_ERROR_HAS(DepthMapsFromProto(bad).status(),
                   "result.path_count: shape [3, 2] != expected [2, 3]");
  bad = r;
  bad.clear_quality();
  EXPECT_ERROR_HAS(DepthMapsFromProto(bad).status(), "result.quality");
  DepthMaps broken = SampleMaps();
  broken.residual.pop_back();
  EXPECT_ERROR_HAS(DepthMapsToProto(broken, &r), "residual");
}

// ------------------------------------------------------------ calibration

CalibrationData SampleCalibration() {
  CalibrationData c;
  c.id = "cam-1";
  c.version = 3;
  c.plan = FrequencyPlan::Default();
  const int n = c.plan.size();
  c.irf_gains = PhasorVector::Constant(n, Complex(0.9, -0.1));
  c.compensation = PhasorMatrix::Identity(n, n);
  c.compensation(0, 1) = Complex(0.01, 0.02);
  c.pdf_compensation = PhasorMatrix::Identity(n, n) * Complex(1, 0.5);
  c.depth_pdf_m = {1.0, 2.0, 3.0};
  c.depth_pdf = {0.2, 0.5, 0.3};
  return c;
}

TEST(CalibrationCodec, RoundTrip) {
  const CalibrationData c = SampleCalibration();
  v1::Calibration proto;
  proto.set_sensor_id("sensor-x");
  CalibrationToProto(c, &proto);
  EXPECT_EQ(proto.sensor_id(), "sensor-x");  // untouched
  EXPECT_EQ(proto.version(), 3u);
  StatusOr<CalibrationData> back = CalibrationFromProto(proto);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->id, "cam-1");
  EXPECT_EQ(back->version, 3);
  EXPECT_EQ(back->plan, c.plan);
  EXPECT_EQ(back->irf_gains, c.irf_gains);
  EXPECT_EQ(back->compensation, c.compensation);
  EXPECT_EQ(back->pdf_compensation, c.pdf_compensation);
  EXPECT_EQ(back->depth_pdf_m, c.depth_pdf_m);
  EXPECT_EQ(back->depth_pdf, c.depth_pdf);
}

TEST(CalibrationCodec, EmptyArraysStayAbsent) {
  CalibrationData c;
  c.id = "bare";
  v1::Calibration proto;
  CalibrationToProto(c, &proto);
  EXPECT_TRUE(IsAbsent(proto.irf_gains()));
  EXPECT_TRUE(IsAbsent(proto.compensation()));
  StatusOr<CalibrationData> back = CalibrationFromProto(proto);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->irf_gains.size(), 0);
  EXPECT_EQ(back->compensation.size(), 0);
}

TEST(CalibrationCodec, ErrorsNameTheField) {
  v1::Calibration proto;
  CalibrationToProto(SampleCalibration(), &proto);
  v1::Calibration bad = proto;
  PackPhasorVector(PhasorVector::Ones(8), bad.mutable_irf_gains());
  EXPECT_ERROR_HAS(CalibrationFromProto(bad).status(),
                   "calibration.irf_gains: expected 16 entries, got 8");
  bad = proto;
  PackPhasorMatrix(PhasorMatrix::Identity(16, 15), bad.mutable_compensation());
  EXPECT_ERROR_HAS(CalibrationFromProto(bad).status(),
                   "calibration.compensation: expected shape [16, 16]");
  bad = proto;
  bad.mutable_pdf_compensation()->set_dtype(v1::DTYPE_FLOAT64);
  EXPECT_ERROR_HAS(CalibrationFromProto(bad).status(),
                   "calibration.pdf_compensation: expected dtype COMPLEX128");
  bad = proto;
  (void)PackFloat64(std::vector<double>{1, 2}, {2}, bad.mutable_depth_pdf());
  EXPECT_ERROR_HAS(CalibrationFromProto(bad).status(),
                   "calibration.depth_pdf: expected 3 entries, got 2");
  bad = proto;
  bad.clear_depth_pdf();
  EXPECT_ERROR_HAS(CalibrationFromProto(bad).status(),
                   "calibration.depth_pdf: absent");
  bad = proto;
  bad.mutable_frequency_plan()->set_base_frequency_hz(-1);
  EXPECT_ERROR_HAS(CalibrationFromProto(bad).status(),
                   "calibration.frequency_plan.base_frequency_hz");
  bad = proto;
  PhasorVector zero_gain = PhasorVector::Ones(16);
  zero_gain(3) = 0;
  PackPhasorVector(zero_gain, bad.mutable_irf_gains());
  EXPECT_EQ(CalibrationFromProto(bad).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(CalibrationId, OnlySafePathComponents) {
  for (const char* ok : {"a", "cam-1", "Lab_3.v2", "0123456789"}) {
    EXPECT_TRUE(IsValidCalibrationId(ok)) << ok;
  }
  for (const char* bad :
       {"", ".", "..", "a/b", "../x", "a b", "caf\xc3\xa9", "x\n"}) {
    EXPECT_FALSE(IsValidCalibrationId(bad)) << bad;
  }
  EXPECT_TRUE(IsValidCalibrationId(std::string(64, 'x')));
  EXPECT_FALSE(IsValidCalibrationId(std::string(65, 'x')));
  EXPECT_ERROR_HAS(ValidateCalibrationId("a/b", "calibration.id"),
                   "calibration.id: \"a?b\" is not a valid calibration id");
}

}  // namespace
}  // namespace tof::wire

namespace tof::wire {
namespace {

TEST(GrpcCodeName, CanonicalNamesAndNothingOutsideTheRange) {
  EXPECT_EQ(GrpcCodeName(0), "OK");
  EXPECT_EQ(GrpcCodeName(3), "INVALID_ARGUMENT");
  EXPECT_EQ(GrpcCodeName(8), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(GrpcCodeName(16), "UNAUTHENTICATED");
  EXPECT_FALSE(GrpcCodeName(-1).has_value());
  EXPECT_FALSE(GrpcCodeName(17).has_value());
}

}  // namespace
}  // namespace tof::wire
