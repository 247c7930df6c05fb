// Runs the real tof-sim binary: every scene renders to the documented files,
// the sweep writes what BuildFromSweep takes, bad input exits 1 with a clear
// message.

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "tof/io/npy.h"
#include "tof/io/png.h"

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string output;  // stdout + stderr
};

Result RunTofSim(const std::string& args) {
  const std::string command =
      std::string(TOF_SIM_BINARY) + " " + args + " 2>&1";
  Result result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 512> buffer;
  while (fgets(buffer.data(), buffer.size(), pipe))
    result.output += buffer.data();
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string OutDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() /
      ("tof_sim_cli_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir.string();
}

TEST(TofSimCliTest, HelpListsOptionsWithDefaults) {
  const Result top = RunTofSim("--help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.output.find("render"), std::string::npos);
  EXPECT_NE(top.output.find("sweep"), std::string::npos);
  const Result render = RunTofSim("render --help");
  EXPECT_EQ(render.exit_code, 0);
  for (const char* option : {"--scene",
                             "--rows",
                             "--cols",
                             "--frames",
                             "--seed",
                             "--out-dir",
                             "--snr-db",
                             "--harmonics-csv",
                             "--correlation-csv",
                             "--transient-npy",
                             "--bin-width-s",
                             "--layout",
                             "--adc-bits",
                             "--full-well-e"}) {
    EXPECT_NE(render.output.find(option), std::string::npos) << option;
  }
  EXPECT_NE(render.output.find("two-bounce"), std::string::npos);
  EXPECT_NE(render.output.find("128"), std::string::npos);  // a default shown
}

class CliSceneTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CliSceneTest, RendersFramesTruthAndPreviews) {
  const std::string dir = OutDir(GetParam());
  const Result r =
      RunTofSim("render --scene " + GetParam() +
                " --rows 32 --cols 48 --frames 2 --out-dir " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto frames = tof::io::ReadNpy(dir + "/frames.npy");
  ASSERT_TRUE(frames.ok()) << frames.status().ToString();
  EXPECT_EQ(frames->dtype, tof::io::NpyDtype::kFloat32);
  EXPECT_EQ(frames->shape, (std::vector<std::int64_t>{2, 32, 48, 4}));
  auto depth = tof::io::ReadNpy(dir + "/truth_depth_m.npy");
  ASSERT_TRUE(depth.ok());
  EXPECT_EQ(depth->shape[1], 8);
  EXPECT_EQ(depth->shape[2], 12);
  auto count = tof::io::ReadNpy(dir + "/truth_path_count.npy");
  ASSERT_TRUE(count.ok());
  EXPECT_EQ(count->dtype, tof::io::NpyDtype::kUint8);
  EXPECT_TRUE(tof::io::ReadNpy(dir + "/truth_path0_depth_m.npy").ok());
  EXPECT_TRUE(tof::io::ReadNpy(dir + "/truth_first_return_depth_m.npy").ok());
  auto png = tof::io::ReadPng(dir + "/preview_truth_path0_depth.png");
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png->width, 12);
  EXPECT_TRUE(fs::exists(dir + "/preview_frame0.png"));
  auto strip = tof::io::ReadPng(dir + "/preview_truth.png");
  ASSERT_TRUE(strip.ok());
  EXPECT_EQ(strip->width, depth->shape[0] * 12 + (depth->shape[0] - 1) * 2);
  EXPECT_TRUE(fs::exists(dir + "/sim.json"));
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    Scenes,
    CliSceneTest,
    ::testing::Values("plane", "ramp", "two-bounce", "three-bounce", "corner"),
    [](const auto& info) {
      std::string name = info.param;
      for (char& ch : name) {
        if (ch == '-') ch = '_';
      }
      return name;
    });

TEST(TofSimCliTest, DifferentialLayoutAndSweep) {
  const std::string dir = OutDir("diff");
  Result r = RunTofSim(
      "render --scene plane --rows 16 --cols 16 --layout differential "
      "--snr-db 30 --out-dir " +
      dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto frames = tof::io::ReadNpy(dir + "/frames.npy");
  ASSERT_TRUE(frames.ok());
  EXPECT_EQ(frames->shape, (std::vector<std::int64_t>{1, 16, 16, 2}));

  const std::string sweep_dir = OutDir("sweep");
  r = RunTofSim("sweep --rows 16 --cols 16 --steps 50 --out-dir " + sweep_dir);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto delays = tof::io::ReadNpy(sweep_dir + "/sweep_delays_s.npy");
  auto measured = tof::io::ReadNpy(sweep_dir + "/sweep_measured.npy");
  ASSERT_TRUE(delays.ok() && measured.ok());
  EXPECT_EQ(delays->dtype, tof::io::NpyDtype::kFloat64);
  EXPECT_EQ(delays->shape, (std::vector<std::int64_t>{50}));
  EXPECT_EQ(measured->dtype, tof::io::NpyDtype::kComplex128);
  EXPECT_EQ(measured->shape, (std::vector<std::int64_t>{16, 50}));
  fs::remove_all(dir);
  fs::remove_all(sweep_dir);
}

TEST(TofSimCliTest, BadInputGetsAClearError) {
  const std::string dir = OutDir("bad");
  struct Case {
    std::string args, needle;
  };
  const Case cases[] = {
      {"render --scene kitchen", "unknown scene 'kitchen'"},
      {"render --rows 30", "rows 30 is not a multiple of the tile height 4"},
      {"render --layout triple", "unknown sample layout 'triple'"},
      {"render --correlation-csv /nonexistent.csv", "cannot open CSV file"},
      {"render --transient-npy /nonexistent.npy", "cannot open .npy file"},
      {"render --correlation cosine", "unknown --correlation 'cosine'"},
      {"render --frames 0", "--frames must be >= 1"},
      {"sweep --steps 1", "at least 2 steps"},
  };
  for (const Case& c : cases) {
    const Result r = RunTofSim(c.args + " --out-dir " + dir);
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.needle), std::string::npos) << c.args << "\n"
                                                          << r.output;
  }
  fs::remove_all(dir);
}

}  // namespace
