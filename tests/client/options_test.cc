// Argument validation of the client tools: load bounds, refinement lists,
// stream configurations, simulation options.

#include <gtest/gtest.h>

#include <cmath>

#include "tof/client/load_options.h"
#include "tof/client/simulated_camera.h"
#include "tof/client/stream_options.h"

namespace tof::client {
namespace {

TEST(LoadOptionsTest, DefaultsAreValid) {
  EXPECT_TRUE(ValidateLoadOptions(LoadOptions{}).ok());
}

TEST(LoadOptionsTest, EnforcesHardBounds) {
  auto with = [](auto change) {
    LoadOptions o;
    change(o);
    return ValidateLoadOptions(o);
  };
  EXPECT_FALSE(with([](LoadOptions& o) { o.streams = 0; }).ok());
  EXPECT_FALSE(
      with([](LoadOptions& o) { o.streams = kMaxLoadStreams + 1; }).ok());
  EXPECT_FALSE(with([](LoadOptions& o) { o.duration_s = 0; }).ok());
  EXPECT_FALSE(with([](LoadOptions& o) { o.duration_s = 601; }).ok());
  EXPECT_TRUE(with([](LoadOptions& o) { o.duration_s = 600; }).ok());
  EXPECT_FALSE(with([](LoadOptions& o) { o.rate_hz = -1; }).ok());
  EXPECT_FALSE(with([](LoadOptions& o) { o.rate_hz = NAN; }).ok());
  EXPECT_FALSE(with([](LoadOptions& o) { o.prerender = 0; }).ok());
  Status too_many = with([](LoadOptions& o) {
    o.streams = 10;
    o.frames_per_stream = kMaxLoadFrames / 5;
  });
  ASSERT_FALSE(too_many.ok());
  EXPECT_NE(too_many.message().find("--frames x --streams"), std::string::npos);
  EXPECT_FALSE(with([](LoadOptions& o) {
                 o.streams = 64;
                 o.rate_hz = 10000;
                 o.duration_s = 600;
               }).ok());
}

TEST(LoadOptionsTest, TargetPolicyApplies) {
  LoadOptions o;
  o.target = "192.168.1.20:50051";
  EXPECT_EQ(ValidateLoadOptions(o).code(), StatusCode::kFailedPrecondition);
  o.allow_remote_test_host = true;
  EXPECT_TRUE(ValidateLoadOptions(o).ok());
  o.target = "9.9.9.9:50051";
  EXPECT_FALSE(ValidateLoadOptions(o).ok());
}

TEST(ParseRefinementListTest, ParsesInOrder) {
  auto r = ParseRefinementList("irf,sc,cadzow");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r,
            (std::vector<Refinement>{Refinement::kIrf,
                                     Refinement::kSelfCompensation,
                                     Refinement::kCadzow}));
  auto pdf = ParseRefinementList("pdf-sc");
  ASSERT_TRUE(pdf.ok());
  EXPECT_EQ(*pdf, (std::vector<Refinement>{Refinement::kPdfSelfCompensation}));
  EXPECT_TRUE(ParseRefinementList("")->empty());
}

TEST(ParseRefinementListTest, RejectsUnknownEmptyAndRepeated) {
  Status unknown = ParseRefinementList("irf,deblur").status();
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.message().find("'deblur'"), std::string::npos);
  EXPECT_FALSE(ParseRefinementList("sc,,irf").ok());
  EXPECT_FALSE(ParseRefinementList("sc,").ok());
  Status twice = ParseRefinementList("sc,sc").status();
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.message().find("twice"), std::string::npos);
}

TEST(MakeStreamConfigTest, BuildsAValidConfig) {
  sim::SensorConfig sensor;
  sensor.rows = 64;
  sensor.cols = 32;
  ReconstructionOptions o;
  o.refine = "sc";
  o.calibration_id = "default";
  o.max_paths = 3;
  auto config = MakeStreamConfig(o, sensor, "cam-7");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->sensor().rows(), 64u);
  EXPECT_EQ(config->sensor().cols(), 32u);
  EXPECT_EQ(config->sensor().sensor_id(), "cam-7");
  EXPECT_EQ(config->sensor().tile().harmonics_size(), 16);
  EXPECT_EQ(config->method(), tof::v1::METHOD_MATRIX_PENCIL);
  EXPECT_EQ(config->max_paths(), 3u);
  ASSERT_EQ(config->refinements_size(), 1);
  EXPECT_EQ(config->refinements(0), tof::v1::REFINEMENT_SC);
  EXPECT_EQ(config->calibration_id(), "default");
  EXPECT_TRUE(config->estimate_path_count());
}

TEST(MakeStreamConfigTest, NamesTheBadFlag) {
  sim::SensorConfig sensor;
  ReconstructionOptions o;
  o.method = "fft";
  Status s = MakeStreamConfig(o, sensor, "x").status();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("--method 'fft'"), std::string::npos);

  o = ReconstructionOptions{};
  o.max_paths = 0;
  EXPECT_NE(
      MakeStreamConfig(o, sensor, "x").status().message().find("--max-paths"),
      std::string::npos);

  // SC without a calibration: the wire validation says which field.
  o = ReconstructionOptions{};
  o.refine = "sc";
  s = MakeStreamConfig(o, sensor, "x").status();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("calibration_id"), std::string::npos)
      << s.message();

  // More paths than the matrix pencil supports for 16 frequencies.
  o = ReconstructionOptions{};
  o.max_paths = 11;
  EXPECT_FALSE(MakeStreamConfig(o, sensor, "x").ok());
}

TEST(MakeStreamConfigTest, PolishFlagsSetOnlyTheGivenFields) {
  sim::SensorConfig sensor;
  ReconstructionOptions o;
  o.refine = "polish";
  auto config = MakeStreamConfig(o, sensor, "x");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_FALSE(config->has_polish());  // no flag: the server's defaults

  o.polish_restarts = 0;
  config = MakeStreamConfig(o, sensor, "x");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  ASSERT_TRUE(config->has_polish());
  EXPECT_TRUE(config->polish().has_residual_restarts());
  EXPECT_EQ(config->polish().residual_restarts(), 0u);
  EXPECT_FALSE(config->polish().has_max_iterations());
  EXPECT_FALSE(config->polish().has_depth_tolerance_m());
  EXPECT_FALSE(config->polish().has_restart_coherence());
  EXPECT_FALSE(config->polish().has_depth_tolerance_sigma());

  o.polish_iterations = 20;
  o.polish_tolerance_m = 1e-6;
  o.polish_restart_coherence = 0.3;
  o.polish_tolerance_sigma = 0.0;
  config = MakeStreamConfig(o, sensor, "x");
  ASSERT_TRUE(config.ok()) << config.status().ToString();
  EXPECT_EQ(config->polish().max_iterations(), 20u);
  EXPECT_EQ(config->polish().depth_tolerance_m(), 1e-6);
  EXPECT_EQ(config->polish().residual_restarts(), 0u);
  EXPECT_EQ(config->polish().restart_coherence(), 0.3);
  EXPECT_TRUE(config->polish().has_depth_tolerance_sigma());
  EXPECT_EQ(config->polish().depth_tolerance_sigma(), 0.0);
}

TEST(MakeStreamConfigTest, RejectsBadPolishFlags) {
  sim::SensorConfig sensor;
  ReconstructionOptions o;
  o.refine = "polish";
  o.polish_restart_coherence = 1.5;
  Status s = MakeStreamConfig(o, sensor, "x").status();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("config.polish.restart_coherence: 1.5 is not in "
                             "[0, 1)"),
            std::string::npos)
      << s.message();

  // A polish flag without polish in --refine would do nothing: refused.
  o = ReconstructionOptions{};
  o.refine = "sc";
  o.calibration_id = "default";
  o.polish_iterations = 4;
  s = MakeStreamConfig(o, sensor, "x").status();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("config.polish: set, but config.refinements does "
                             "not include polish"),
            std::string::npos)
      << s.message();
}

TEST(SimulationOptionsTest, ValidatesEachFlag) {
  EXPECT_TRUE(ValidateSimulationOptions(SimulationOptions{}).ok());
  auto with = [](auto change) {
    SimulationOptions o;
    change(o);
    return ValidateSimulationOptions(o);
  };
  Status scene = with([](SimulationOptions& o) { o.scene = "moon"; });
  ASSERT_FALSE(scene.ok());
  EXPECT_NE(scene.message().find("two-bounce"), std::string::npos);
  EXPECT_FALSE(with([](SimulationOptions& o) { o.rows = 130; }).ok());
  EXPECT_FALSE(with([](SimulationOptions& o) { o.cols = 0; }).ok());
  EXPECT_FALSE(with([](SimulationOptions& o) { o.correlation = "x"; }).ok());
  EXPECT_FALSE(with([](SimulationOptions& o) { o.noise = "loud"; }).ok());
  EXPECT_FALSE(with([](SimulationOptions& o) { o.snr_db = INFINITY; }).ok());
  EXPECT_FALSE(with([](SimulationOptions& o) { o.layout = "three-tap"; }).ok());
  EXPECT_FALSE(with([](SimulationOptions& o) { o.sample_type = "int8"; }).ok());
  EXPECT_TRUE(
      with([](SimulationOptions& o) { o.sample_type = "uint16"; }).ok());
  Status codes_differential = with([](SimulationOptions& o) {
    o.sample_type = "uint16";
    o.layout = "differential";
  });
  ASSERT_FALSE(codes_differential.ok());
  EXPECT_NE(codes_differential.message().find("four-tap"), std::string::npos);
  EXPECT_TRUE(with([](SimulationOptions& o) {
                o.sample_type = "int16";
                o.layout = "differential";
              }).ok());
  Status signed_four_tap =
      with([](SimulationOptions& o) { o.sample_type = "int16"; });
  ASSERT_FALSE(signed_four_tap.ok());
  EXPECT_NE(signed_four_tap.message().find("--layout differential"),
            std::string::npos);
  EXPECT_FALSE(with([](SimulationOptions& o) {
                 o.sample_type = "int16";
                 o.layout = "differential";
                 o.noise = "ideal";
               }).ok());
}

}  // namespace
}  // namespace tof::client
