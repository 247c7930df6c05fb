// The client's own glue, without a network: simulated camera -> RawFrame
// message -> tof_wire -> core pipeline -> DepthResult message -> per-path
// RMSE against the camera's ground truth. Catches layout and unit mistakes
// between the simulator's truth planes and the result planes.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "tof/client/path_rmse.h"
#include "tof/client/simulated_camera.h"
#include "tof/client/stream_options.h"
#include "tof/pipeline.h"
#include "tof/wire/depth_result_codec.h"
#include "tof/wire/raw_frame_codec.h"
#include "tof/wire/stream_config.h"

namespace tof::client {
namespace {

struct Outcome {
  RmseReport rmse;
  int macro_rows = 0;
};

Outcome Reconstruct(const SimulationOptions& sim_options,
                    const ReconstructionOptions& rec_options,
                    int frames) {
  Outcome out;
  auto camera = SimulatedCamera::Create(sim_options);
  EXPECT_TRUE(camera.ok()) << camera.status().ToString();
  if (!camera.ok()) return out;
  auto config = MakeStreamConfig(
      rec_options, camera->sensor().config(), sim_options.sensor_id);
  EXPECT_TRUE(config.ok()) << config.status().ToString();
  auto settings = wire::StreamSettingsFromProto(*config);
  EXPECT_TRUE(settings.ok());
  auto pipeline = Pipeline::Create(settings->pipeline, nullptr);
  EXPECT_TRUE(pipeline.ok()) << pipeline.status().ToString();
  if (!pipeline.ok()) return out;
  const sim::GroundTruth& truth = camera->truth();
  PathRmseAccumulator acc(settings->pipeline.plan.unambiguous_range_m());
  for (int i = 0; i < frames; ++i) {
    tof::v1::RawFrame frame;
    EXPECT_TRUE(camera->RenderFrame(i, 30.0, &frame).ok());
    EXPECT_EQ(frame.frame_id(), static_cast<std::uint64_t>(i));
    auto decoded = wire::RawFrameFromProto(frame, settings->geometry);
    EXPECT_TRUE(decoded.ok()) << decoded.status().ToString();
    DepthMaps maps;
    EXPECT_TRUE((*pipeline)->Run(decoded->view(), nullptr, &maps).ok());
    tof::v1::DepthResult result;
    EXPECT_TRUE(wire::DepthMapsToProto(maps, &result).ok());
    auto back = wire::DepthMapsFromProto(result);
    EXPECT_TRUE(back.ok());
    EXPECT_TRUE(
        acc.Add({truth.rows, truth.cols, truth.max_paths, truth.depth_m},
                {back->rows, back->cols, back->max_paths, back->depth_m})
            .ok());
  }
  out.rmse = acc.Report();
  out.macro_rows = truth.rows;
  return out;
}

TEST(ClientPipelineTest, NoiseFreeTwoBounceIsRecoveredExactly) {
  SimulationOptions sim_options;
  sim_options.rows = 64;
  sim_options.cols = 64;
  sim_options.correlation = "ideal";
  sim_options.noise = "ideal";
  ReconstructionOptions rec;
  rec.max_paths = 2;
  const Outcome out = Reconstruct(sim_options, rec, 1);
  ASSERT_EQ(out.rmse.paths.size(), 2u);
  // 16 x 16 macro-pixels, each has a first path.
  EXPECT_EQ(out.rmse.paths[0].pixels + out.rmse.paths[0].missing, 256u);
  EXPECT_EQ(out.rmse.paths[0].missing, 0u);
  EXPECT_LT(out.rmse.paths[0].rmse_m, 1e-3);
  // The two-bounce rectangles: a second path exists on some pixels only.
  EXPECT_GT(out.rmse.paths[1].pixels, 0u);
  EXPECT_LT(out.rmse.paths[1].pixels, 256u);
  EXPECT_LT(out.rmse.paths[1].rmse_m, 1e-2);
}

// Frame 2 of the two-bounce scene, 32 x 32 subpixels in `layout`, as
// float32 samples and as `sample_type` ADC codes.
void RenderAsSamplesAndCodes(const std::string& layout,
                             const std::string& sample_type,
                             tof::v1::RawFrame* samples,
                             tof::v1::RawFrame* codes) {
  SimulationOptions sim_options;
  sim_options.rows = 32;
  sim_options.cols = 32;
  sim_options.scene = "two-bounce";
  sim_options.layout = layout;
  auto as_float = SimulatedCamera::Create(sim_options);
  sim_options.sample_type = sample_type;
  auto as_codes = SimulatedCamera::Create(sim_options);
  ASSERT_TRUE(as_float.ok() && as_codes.ok());
  ASSERT_TRUE(as_float->RenderFrame(2, 0, samples).ok());
  Status rendered = as_codes->RenderFrame(2, 0, codes);
  ASSERT_TRUE(rendered.ok()) << rendered.ToString();
  // Two bytes per sample instead of four.
  EXPECT_EQ(2 * codes->samples().data().size(),
            samples->samples().data().size());
}

// The pipeline (two paths, no refinement) gives the same depths, bit for
// bit, on both frames.
void ExpectSameDepths(const RawFrameView& a, const RawFrameView& b) {
  PipelineConfig config;
  config.max_paths = 2;
  auto pipeline = Pipeline::Create(config, nullptr);
  ASSERT_TRUE(pipeline.ok());
  DepthMaps from_a, from_b;
  ASSERT_TRUE((*pipeline)->Run(a, nullptr, &from_a).ok());
  ASSERT_TRUE((*pipeline)->Run(b, nullptr, &from_b).ok());
  ASSERT_EQ(from_a.depth_m.size(), from_b.depth_m.size());
  for (std::size_t i = 0; i < from_a.depth_m.size(); ++i) {
    if (std::isnan(from_a.depth_m[i])) {
      EXPECT_TRUE(std::isnan(from_b.depth_m[i])) << i;
    } else {
      EXPECT_EQ(from_a.depth_m[i], from_b.depth_m[i]) << i;
    }
  }
}

// uint16 ADC codes on the wire carry exactly what float32 carries for the
// sensor model's ADC output: the same depths, half the bytes.
TEST(ClientPipelineTest, Uint16CodesGiveTheSameDepthsAsFloat32) {
  tof::v1::RawFrame f32, u16;
  RenderAsSamplesAndCodes("four-tap", "uint16", &f32, &u16);
  EXPECT_EQ(u16.samples().dtype(), tof::v1::DTYPE_UINT16);
  const wire::FrameGeometry geometry{32, 32, SampleLayout::kFourTap, ""};
  auto a = wire::RawFrameFromProto(f32, geometry);
  auto b = wire::RawFrameFromProto(u16, geometry);
  ASSERT_TRUE(a.ok() && b.ok());
  ExpectSameDepths(a->view(), b->view());
  // Codes need the ADC output: electrons (--noise ideal) are refused.
  SimulationOptions ideal;
  ideal.sample_type = "uint16";
  ideal.noise = "ideal";
  EXPECT_FALSE(SimulatedCamera::Create(ideal).ok());
}

// int16 differential codes carry the differential readout's ADC output
// exactly: the same depths as its float32 samples, half the bytes (a
// quarter of four-tap float32's).
TEST(ClientPipelineTest, Int16DifferentialCodesGiveTheSameDepthsAsFloat32) {
  tof::v1::RawFrame f32, i16;
  RenderAsSamplesAndCodes("differential", "int16", &f32, &i16);
  EXPECT_EQ(i16.samples().dtype(), tof::v1::DTYPE_INT16);
  EXPECT_EQ(i16.samples().data().size(), 32u * 32u * 2u * 2u);
  const wire::FrameGeometry geometry{32, 32, SampleLayout::kDifferential, ""};
  auto a = wire::RawFrameFromProto(f32, geometry);
  auto b = wire::RawFrameFromProto(i16, geometry);
  ASSERT_TRUE(a.ok() && b.ok());
  // The codes are signed: some differences are negative.
  EXPECT_TRUE(std::any_of(b->view().signed_codes.begin(),
                          b->view().signed_codes.end(),
                          [](std::int16_t c) { return c < 0; }));
  ExpectSameDepths(a->view(), b->view());
}

TEST(ClientPipelineTest, HarmonicDistortionShowsUpWithoutCompensation) {
  // The default distorted sensor without self-compensation: a bias that
  // the RMSE must see (the reason `calib build` and --refine sc exist).
  SimulationOptions sim_options;
  sim_options.rows = 32;
  sim_options.cols = 32;
  sim_options.correlation = "distorted";
  sim_options.noise = "ideal";
  sim_options.scene = "ramp";
  ReconstructionOptions rec;
  rec.max_paths = 1;
  const Outcome distorted = Reconstruct(sim_options, rec, 1);
  sim_options.correlation = "ideal";
  const Outcome ideal = Reconstruct(sim_options, rec, 1);
  ASSERT_EQ(distorted.rmse.paths.size(), 1u);
  ASSERT_EQ(ideal.rmse.paths.size(), 1u);
  EXPECT_LT(ideal.rmse.paths[0].rmse_m, 1e-3);
  EXPECT_GT(distorted.rmse.paths[0].rmse_m, 5 * ideal.rmse.paths[0].rmse_m);
}

}  // namespace
}  // namespace tof::client
