#include "tof/decode.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "support/phasor_model.h"

namespace tof {
namespace {

// Tap samples whose four-bucket combination is exactly `x`, with an offset
// `dc` common to all taps (ambient light; the differential cancels it):
// m(0) - m(pi) = Re X, m(3pi/2) - m(pi/2) = Im X.
void WriteTaps(Complex x, float dc, float* taps) {
  taps[0] = dc + 0.5f * static_cast<float>(x.real());  // m(0)
  taps[1] = dc - 0.5f * static_cast<float>(x.real());  // m(pi)
  taps[2] = dc - 0.5f * static_cast<float>(x.imag());  // m(pi/2)
  taps[3] = dc + 0.5f * static_cast<float>(x.imag());  // m(3pi/2)
}

struct Synthesized {
  std::vector<float> samples;
  std::vector<PhasorVector> truth;  // per macro-pixel, plan order
};

Synthesized Synthesize(int rows,
                       int cols,
                       const MosaicTile& tile,
                       const FrequencyPlan& plan,
                       SampleLayout layout) {
  Synthesized s;
  const int spp = SamplesPerSubpixel(layout);
  s.samples.resize(static_cast<std::size_t>(rows) * cols * spp);
  const int mr = rows / tile.height(), mc = cols / tile.width();
  for (int p = 0; p < mr * mc; ++p) {
    s.truth.push_back(testing::IdealPhasors(
        plan, {{0.37 * p + 1.0, 100.0 + p}, {20.0 - 0.1 * p, 30.0}}));
  }
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int pixel = (r / tile.height()) * mc + c / tile.width();
      const int l =
          plan.IndexOf(tile.harmonic_at(r % tile.height(), c % tile.width()));
      const Complex x = s.truth[pixel][l];
      float* out = &s.samples[(static_cast<std::size_t>(r) * cols + c) * spp];
      if (layout == SampleLayout::kFourTap) {
        WriteTaps(x, 500.0f, out);
      } else {
        out[0] = static_cast<float>(x.real());   // m(0) - m(pi)
        out[1] = static_cast<float>(-x.imag());  // m(pi/2) - m(3pi/2)
      }
    }
  }
  return s;
}

TEST(Decode, FourTapFrameDecodesToTheExactPhasors) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const MosaicTile tile = MosaicTile::Default();
  Synthesized s = Synthesize(8, 12, tile, plan, SampleLayout::kFourTap);
  auto cube = Decode({8, 12, SampleLayout::kFourTap, s.samples}, tile, plan);
  ASSERT_TRUE(cube.ok()) << cube.status().ToString();
  ASSERT_EQ(cube->rows, 2);
  ASSERT_EQ(cube->cols, 3);
  for (int p = 0; p < 6; ++p) {
    EXPECT_TRUE(testing::VectorsNear(cube->data.col(p), s.truth[p], 1e-3)) << p;
  }
}

TEST(Decode, DifferentialFrameAndPermutedTile) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  std::vector<int> permuted = {
      16, 3, 9, 1, 12, 5, 2, 14, 7, 11, 4, 15, 8, 6, 13, 10};
  const MosaicTile tile = *MosaicTile::Create(4, 4, permuted);
  Synthesized s = Synthesize(4, 8, tile, plan, SampleLayout::kDifferential);
  auto cube =
      Decode({4, 8, SampleLayout::kDifferential, s.samples}, tile, plan);
  ASSERT_TRUE(cube.ok()) << cube.status().ToString();
  for (int p = 0; p < 2; ++p) {
    EXPECT_TRUE(testing::VectorsNear(cube->data.col(p), s.truth[p], 1e-3));
  }
}

TEST(Decode, NonSquareTileForEightFrequencies) {
  const FrequencyPlan plan = *FrequencyPlan::FirstHarmonics(8);
  const MosaicTile tile = *MosaicTile::ForPlan(plan, 2, 4);
  Synthesized s = Synthesize(4, 8, tile, plan, SampleLayout::kFourTap);
  auto cube = Decode({4, 8, SampleLayout::kFourTap, s.samples}, tile, plan);
  ASSERT_TRUE(cube.ok());
  EXPECT_EQ(cube->rows, 2);
  EXPECT_EQ(cube->cols, 2);
  EXPECT_TRUE(testing::VectorsNear(cube->data.col(3), s.truth[3], 1e-3));
}

TEST(Decode, RejectsBadFrames) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const MosaicTile tile = MosaicTile::Default();
  std::vector<float> samples(8 * 8 * 4, 1.0f);
  // Not a multiple of the tile.
  auto bad_size = Decode({6,
                          8,
                          SampleLayout::kFourTap,
                          std::span<const float>(samples).first(6 * 8 * 4)},
                         tile,
                         plan);
  ASSERT_FALSE(bad_size.ok());
  EXPECT_NE(bad_size.status().message().find("multiple"), std::string::npos);
  // Wrong sample count.
  auto short_frame = Decode({8,
                             8,
                             SampleLayout::kFourTap,
                             std::span<const float>(samples).first(100)},
                            tile,
                            plan);
  ASSERT_FALSE(short_frame.ok());
  EXPECT_NE(short_frame.status().message().find("expected 256"),
            std::string::npos);
  // NaN and Inf name the subpixel.
  samples[(5 * 8 + 2) * 4 + 1] = std::numeric_limits<float>::quiet_NaN();
  auto nan = Decode({8, 8, SampleLayout::kFourTap, samples}, tile, plan);
  ASSERT_FALSE(nan.ok());
  EXPECT_NE(nan.status().message().find("row 5, column 2"), std::string::npos)
      << nan.status().message();
  samples[(5 * 8 + 2) * 4 + 1] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(
      Decode({8, 8, SampleLayout::kFourTap, samples}, tile, plan).ok());
  // Finite but beyond what the outputs can represent (amplitude +Inf).
  samples[(5 * 8 + 2) * 4 + 1] = 3e38f;
  auto huge = Decode({8, 8, SampleLayout::kFourTap, samples}, tile, plan);
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.status().message(),
            "frame: sample out of range at subpixel row 5, column 2: a tap "
            "difference of 3e+38, beyond the 1e+24 the outputs can represent");
  samples[(5 * 8 + 2) * 4 + 1] = 1e20f;  // large, but representable
  EXPECT_TRUE(Decode({8, 8, SampleLayout::kFourTap, samples}, tile, plan).ok());
  // A tile that does not cover the plan.
  const MosaicTile small = *MosaicTile::Create(2, 2, {1, 2, 3, 4});
  std::vector<float> ok_samples(8 * 8 * 4, 1.0f);
  auto uncovered =
      Decode({8, 8, SampleLayout::kFourTap, ok_samples}, small, plan);
  ASSERT_FALSE(uncovered.ok());
  EXPECT_NE(uncovered.status().message().find("harmonic 5"), std::string::npos);
}

// Decoding in blocks (as the pipeline does on its pool) gives the same
// columns as the whole-frame decode, for ranges that start and end inside a
// macro-pixel row, with a tile that averages a duplicated harmonic.
TEST(FrameDecoder, AnyRangeEqualsTheWholeFrameDecode) {
  const FrequencyPlan plan = *FrequencyPlan::FirstHarmonics(3);
  const MosaicTile tile = *MosaicTile::Create(2, 2, {1, 2, 3, 1});
  for (SampleLayout layout :
       {SampleLayout::kFourTap, SampleLayout::kDifferential}) {
    Synthesized s =
        Synthesize(8, 12, tile, plan, layout);  // 4 x 6 macro-pixels
    const RawFrameView frame{8, 12, layout, s.samples};
    auto cube = Decode(frame, tile, plan);
    ASSERT_TRUE(cube.ok()) << cube.status().ToString();
    auto decoder = FrameDecoder::Create(tile, plan);
    ASSERT_TRUE(decoder.ok());
    ASSERT_TRUE(decoder->CheckFrame(frame).ok());
    for (int first : {0, 4, 7, 23}) {
      const int count = std::min(9, 24 - first);
      PhasorMatrix block(plan.size(), count);
      ASSERT_TRUE(decoder->DecodeRange(frame, first, block).ok());
      for (int p = 0; p < count; ++p) {
        EXPECT_TRUE(
            testing::VectorsNear(block.col(p), cube->data.col(first + p), 0))
            << "first " << first << " pixel " << p;
        EXPECT_TRUE(
            testing::VectorsNear(block.col(p), s.truth[first + p], 1e-3));
      }
    }
  }
}

// uint16 ADC codes decode exactly like the same values as float32.
TEST(FrameDecoder, Uint16CodesDecodeLikeTheirFloatValues) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const MosaicTile tile = MosaicTile::Default();
  std::vector<std::uint16_t> codes(8 * 8 * 4);
  std::vector<float> values(codes.size());
  for (std::size_t i = 0; i < codes.size(); ++i) {
    codes[i] = static_cast<std::uint16_t>((i * 2654435761u) % 4096);
    values[i] = static_cast<float>(codes[i]);
  }
  auto from_codes =
      Decode({8, 8, SampleLayout::kFourTap, {}, codes}, tile, plan);
  auto from_floats = Decode({8, 8, SampleLayout::kFourTap, values}, tile, plan);
  ASSERT_TRUE(from_codes.ok()) << from_codes.status().ToString();
  ASSERT_TRUE(from_floats.ok());
  EXPECT_EQ(from_codes->data, from_floats->data);
  // Codes are unsigned, so not differential samples; and one kind at a time.
  auto differential = Decode({8,
                              8,
                              SampleLayout::kDifferential,
                              {},
                              std::span<const std::uint16_t>(codes).first(128)},
                             tile,
                             plan);
  ASSERT_FALSE(differential.ok());
  EXPECT_NE(differential.status().message().find("four-tap"),
            std::string::npos);
  auto both = Decode({8, 8, SampleLayout::kFourTap, values, codes}, tile, plan);
  ASSERT_FALSE(both.ok());
  EXPECT_NE(both.status().message().find("both"), std::string::npos);
}

// int16 differential codes are the two differences the four-tap decode
// forms: a differential frame of m(0) - m(pi) and m(pi/2) - m(3pi/2)
// decodes exactly like the four-tap uint16 frame of those taps.
TEST(FrameDecoder, Int16DifferentialCodesDecodeLikeTheirFourTapCodes) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const MosaicTile tile = MosaicTile::Default();
  const int subpixels = 8 * 12;
  std::vector<std::uint16_t> taps(subpixels * 4);
  for (std::size_t i = 0; i < taps.size(); ++i) {
    taps[i] = static_cast<std::uint16_t>((i * 2654435761u) % 4096);
  }
  std::vector<std::int16_t> differences(subpixels * 2);
  for (int s = 0; s < subpixels; ++s) {
    differences[2 * s] =
        static_cast<std::int16_t>(taps[4 * s] - taps[4 * s + 1]);
    differences[2 * s + 1] =
        static_cast<std::int16_t>(taps[4 * s + 2] - taps[4 * s + 3]);
  }
  auto four_tap = Decode({8, 12, SampleLayout::kFourTap, {}, taps}, tile, plan);
  auto differential = Decode(
      {8, 12, SampleLayout::kDifferential, {}, {}, differences}, tile, plan);
  ASSERT_TRUE(four_tap.ok()) << four_tap.status().ToString();
  ASSERT_TRUE(differential.ok()) << differential.status().ToString();
  EXPECT_EQ(four_tap->data, differential->data);
  // Signed codes are differential only, and one kind at a time.
  auto wrong_layout = Decode({8,
                              12,
                              SampleLayout::kFourTap,
                              {},
                              {},
                              std::span<const std::int16_t>(differences)},
                             tile,
                             plan);
  ASSERT_FALSE(wrong_layout.ok());
  EXPECT_NE(wrong_layout.status().message().find("differential layout"),
            std::string::npos);
  std::vector<float> floats(differences.begin(), differences.end());
  auto both =
      Decode({8, 12, SampleLayout::kDifferential, floats, {}, differences},
             tile,
             plan);
  ASSERT_FALSE(both.ok());
  EXPECT_NE(both.status().message().find("float32 samples and int16 codes"),
            std::string::npos)
      << both.status().message();
  auto from_floats =
      Decode({8, 12, SampleLayout::kDifferential, floats}, tile, plan);
  ASSERT_TRUE(from_floats.ok());
  EXPECT_EQ(from_floats->data, differential->data);
}

TEST(FrameDecoder, NonFiniteSampleInARangeNamesItsSubpixel) {
  const FrequencyPlan plan = FrequencyPlan::Default();
  const MosaicTile tile = MosaicTile::Default();
  std::vector<float> samples(8 * 16 * 4, 1.0f);
  samples[(6 * 16 + 13) * 4 + 3] = std::numeric_limits<float>::infinity();
  const RawFrameView frame{8, 16, SampleLayout::kFourTap, samples};
  auto decoder = FrameDecoder::Create(tile, plan);
  ASSERT_TRUE(decoder.ok());
  PhasorMatrix block(plan.size(), 3);
  // Macro-pixels 4..6 hold macro row 1 (subpixel rows 4-7), columns 0..2.
  EXPECT_TRUE(decoder->DecodeRange(frame, 4, block.leftCols(3)).ok());
  PhasorMatrix last(plan.size(), 1);
  Status s =
      decoder->DecodeRange(frame, 7, last);  // macro (1, 3): columns 12-15
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("row 6, column 13"), std::string::npos)
      << s.message();
}

}  // namespace
}  // namespace tof
