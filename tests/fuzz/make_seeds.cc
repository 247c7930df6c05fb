// tof-fuzz-seeds: writes the seed corpus of every fuzz target from real
// messages built with the project's own types (tof_wire, the simulator, the
// client's recording writer), so the seeds stay in step with the proto.
//
// Usage: tof-fuzz-seeds [--help] OUT_DIR
// Writes OUT_DIR/<target>/<name> for each target of tests/fuzz (existing
// files of the same names are replaced). Exit status 0, or 1 when a seed
// cannot be built or written (the message says which).

#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "reconstruction_harness.h"
#include "synthetic_sweep.h"
#include "tof/client/calibration_sweep.h"
#include "tof/client/recording.h"
#include "tof/client/simulated_camera.h"
#include "tof/io/npy.h"
#include "tof/server/calibration_service.h"
#include "tof/v1/reconstruction.pb.h"
#include "tof/wire/raw_frame_codec.h"
#include "tof/wire/stream_config.h"

namespace {

namespace fs = std::filesystem;
using tof::Method;
using tof::Refinement;

[[noreturn]] void Fail(const std::string& what) {
  std::fprintf(stderr, "tof-fuzz-seeds: %s\n", what.c_str());
  std::exit(1);
}

template <typename T>
T Must(tof::StatusOr<T> value, const std::string& what) {
  if (!value.ok()) Fail(what + ": " + value.status().message());
  return std::move(value).value();
}

void Must(const tof::Status& status, const std::string& what) {
  if (!status.ok()) Fail(what + ": " + status.message());
}

class SeedWriter final {
 public:
  explicit SeedWriter(fs::path root) : root_(std::move(root)) {}
  void Write(const std::string& target,
             const std::string& name,
             const std::string& bytes) const {
    const fs::path dir = root_ / target;
    fs::create_directories(dir);
    std::ofstream out(dir / name, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out) Fail("cannot write " + (dir / name).string());
  }
  const fs::path& root() const { return root_; }

 private:
  fs::path root_;
};

// One stream configuration of the seeds: a geometry, a method and the
// refinements, with a calibration when a refinement needs one.
struct StreamCase {
  std::string name;
  bool small_plan = false;  // l = 1..4 on a 2 x 2 tile, else the default
  int rows = 16;
  int cols = 16;
  tof::SampleLayout layout = tof::SampleLayout::kFourTap;
  std::string sample_type = "float32";  // float32 | uint16 | int16
  Method method = Method::kMatrixPencil;
  int max_paths = 2;
  std::vector<Refinement> refinements;
};

tof::wire::StreamSettings Settings(const StreamCase& c) {
  tof::wire::StreamSettings s;
  if (c.small_plan) {
    s.pipeline.plan = Must(tof::FrequencyPlan::FirstHarmonics(4), "plan");
    s.pipeline.tile =
        Must(tof::MosaicTile::ForPlan(s.pipeline.plan, 2, 2), "tile");
  }
  s.pipeline.method = c.method;
  s.pipeline.max_paths = c.max_paths;
  s.pipeline.refinements = c.refinements;
  s.pipeline.idft.lambda = 100;
  s.pipeline.cadzow_iterations = 3;
  s.pipeline.polish.max_iterations = 3;
  s.geometry.rows = c.rows;
  s.geometry.cols = c.cols;
  s.geometry.layout = c.layout;
  s.geometry.sensor_id = "fuzz-sensor";
  for (Refinement r : c.refinements) {
    if (tof::RefinementNeedsCalibration(r)) {
      s.calibration_id = c.small_plan ? tof::fuzz::kSmallPlanCalibrationId
                                      : tof::fuzz::kDefaultPlanCalibrationId;
    }
  }
  return s;
}

// Frames of a case: the simulator's two-bounce scene for the default plan
// (which it models), a smooth synthetic pattern for the small plan.
std::vector<tof::v1::RawFrame> Frames(const StreamCase& c, int count) {
  std::vector<tof::v1::RawFrame> frames(count);
  if (!c.small_plan) {
    tof::client::SimulationOptions sim;
    sim.rows = c.rows;
    sim.cols = c.cols;
    sim.layout =
        c.layout == tof::SampleLayout::kFourTap ? "four-tap" : "differential";
    sim.sample_type = c.sample_type;
    const auto camera =
        Must(tof::client::SimulatedCamera::Create(sim), "camera " + c.name);
    for (int i = 0; i < count; ++i) {
      Must(camera.RenderFrame(i, 30.0, &frames[i]), "frame " + c.name);
    }
    return frames;
  }
  const int taps = tof::SamplesPerSubpixel(c.layout);
  std::vector<float> samples(static_cast<std::size_t>(c.rows) * c.cols * taps);
  for (int i = 0; i < count; ++i) {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      samples[k] = 200.0f + 80.0f * std::sin(0.37f * k + i) +
                   (c.layout == tof::SampleLayout::kFourTap ? 300.0f : 0.0f);
    }
    tof::RawFrameView view;
    view.rows = c.rows;
    view.cols = c.cols;
    view.layout = c.layout;
    view.samples = samples;
    Must(tof::wire::RawFrameToProto(view, i, i * 33000000ll, &frames[i]),
         "frame " + c.name);
  }
  return frames;
}

std::vector<StreamCase> StreamCases() {
  using R = Refinement;
  std::vector<StreamCase> cases;
  const std::vector<std::pair<std::string, std::vector<R>>> chains = {
      {"none", {}},
      {"irf", {R::kIrf}},
      {"sc", {R::kSelfCompensation}},
      {"pdfsc", {R::kPdfSelfCompensation}},
      {"cadzow", {R::kCadzow}},
      {"irf-cadzow", {R::kIrf, R::kCadzow}},
      {"sc-polish", {R::kSelfCompensation, R::kPolish}},
      {"irf-pdfsc-cadzow-polish",
       {R::kIrf, R::kPdfSelfCompensation, R::kCadzow, R::kPolish}},
  };
  const std::vector<std::pair<std::string, Method>> methods = {
      {"baseline", Method::kBaseline},
      {"idft", Method::kIdft},
      {"mp", Method::kMatrixPencil},
  };
  for (const auto& [method_name, method] : methods) {
    for (const auto& [chain_name, chain] : chains) {
      StreamCase c;
      c.name = method_name + "-" + chain_name;
      c.method = method;
      c.max_paths = method == Method::kBaseline ? 1 : 2;
      c.refinements = chain;
      cases.push_back(c);
    }
  }
  const std::vector<std::tuple<std::string, tof::SampleLayout, std::string>>
      encodings = {
          {"uint16", tof::SampleLayout::kFourTap, "uint16"},
          {"diff-float32", tof::SampleLayout::kDifferential, "float32"},
          {"diff-int16", tof::SampleLayout::kDifferential, "int16"},
      };
  for (const auto& [name, layout, type] : encodings) {
    StreamCase c;
    c.name = "mp-sc-" + name;
    c.layout = layout;
    c.sample_type = type;
    c.refinements = {R::kSelfCompensation};
    cases.push_back(c);
  }
  for (const auto& [method_name, method] : methods) {
    StreamCase c;
    c.name = "small-" + method_name + "-irf-sc";
    c.small_plan = true;
    c.rows = 8;
    c.cols = 8;
    c.method = method;
    c.max_paths = 1;
    c.refinements = {R::kIrf, R::kSelfCompensation};
    cases.push_back(c);
  }
  StreamCase diff;
  diff.name = "small-mp-diff-cadzow";
  diff.small_plan = true;
  diff.rows = 8;
  diff.cols = 6;
  diff.layout = tof::SampleLayout::kDifferential;
  diff.max_paths = 1;
  diff.refinements = {Refinement::kCadzow};
  cases.push_back(diff);
  return cases;
}

std::string Delimited(
    const std::vector<tof::v1::ReconstructRequest>& requests) {
  std::string bytes;
  google::protobuf::io::StringOutputStream out(&bytes);
  for (const auto& r : requests) {
    if (!google::protobuf::util::SerializeDelimitedToZeroCopyStream(r, &out)) {
      Fail("cannot serialise a request");
    }
  }
  return bytes;
}

void WriteReconstructionSeeds(const SeedWriter& seeds) {
  for (const StreamCase& c : StreamCases()) {
    const tof::v1::StreamConfig config =
        tof::wire::StreamSettingsToProto(Settings(c));
    const std::vector<tof::v1::RawFrame> frames = Frames(c, 2);
    std::vector<tof::v1::ReconstructRequest> stream(1);
    *stream[0].mutable_config() = config;
    for (const auto& frame : frames) {
      stream.emplace_back();
      *stream.back().mutable_frame() = frame;
    }
    seeds.Write("reconstruct_stream", c.name, Delimited(stream));

    tof::v1::ReconstructFrameRequest unary;
    *unary.mutable_config() = config;
    *unary.mutable_frame() = frames[0];
    seeds.Write("reconstruct_frame", c.name, unary.SerializeAsString());

    // The recording of the same stream, written by the client's writer.
    const fs::path path = seeds.root() / ".recording.tmp";
    auto writer =
        Must(tof::client::RecordingWriter::Create(path.string(), config),
             "recording " + c.name);
    for (const auto& frame : frames) Must(writer->Append(frame), "append");
    Must(writer->Close(), "close");
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)),
                            std::istreambuf_iterator<char>());
    seeds.Write("recording", c.name, bytes);
    fs::remove(path);
  }
}

void WriteCalibrationSeeds(const SeedWriter& seeds) {
  const tof::FrequencyPlan small =
      Must(tof::FrequencyPlan::FirstHarmonics(4), "plan");
  struct Sweep {
    std::string name;
    tof::v1::BuildFromSweepRequest request;
  };
  std::vector<Sweep> sweeps = {
      {"default-both",
       tof::fuzz::SyntheticSweepRequest(
           tof::FrequencyPlan::Default(), "cal-default", 24)},
      {"small-both", tof::fuzz::SyntheticSweepRequest(small, "cal-small", 12)},
  };
  Sweep sc = sweeps[1];
  sc.name = "small-sc";
  sc.request.set_kind(tof::v1::COMPENSATION_KIND_SC);
  sc.request.clear_depth_pdf();
  sc.request.clear_irf_gains();
  sweeps.push_back(sc);
  Sweep pdf = sweeps[1];
  pdf.name = "small-pdfsc";
  pdf.request.set_kind(tof::v1::COMPENSATION_KIND_PDF_SC);
  sweeps.push_back(pdf);
  // A simulated sweep as `tof-client calib build` makes it.
  tof::client::SweepRequestOptions simulated;
  simulated.id = "cal-sim";
  simulated.kind = "sc";
  simulated.steps = 20;
  simulated.simulation.rows = 16;
  simulated.simulation.cols = 16;
  sweeps.push_back({"simulated-sc",
                    Must(tof::client::MakeBuildFromSweepRequest(simulated),
                         "simulated sweep")});

  for (const Sweep& s : sweeps) {
    seeds.Write("build_from_sweep", s.name, s.request.SerializeAsString());
    tof::v1::Calibration calibration;
    const grpc::Status built =
        tof::server::CalibrationFromSweep(s.request, &calibration);
    if (!built.ok()) Fail("sweep " + s.name + ": " + built.error_message());
    calibration.set_version(3);
    calibration.set_create_time_ns(1766000000000000000ll);
    seeds.Write("calibration", s.name, calibration.SerializeAsString());
  }
  tof::v1::Calibration empty;
  empty.set_id("empty");
  empty.set_version(1);
  seeds.Write("calibration", "no-arrays", empty.SerializeAsString());
}

void WriteServerOptionsSeeds(const SeedWriter& seeds) {
  seeds.Write("server_options", "empty.json", "{}");
  seeds.Write("server_options",
              "listen.json",
              R"({"listen": "0.0.0.0:50051", "metrics-listen": ""})");
  seeds.Write("server_options", "all.json", R"({
  "listen": "127.0.0.1:0",
  "metrics-listen": "127.0.0.1:9464",
  "calibration-store": "dir:/var/lib/tof/calibrations",
  "token-file": "/run/secrets/token",
  "allow-unauthenticated-writes": false,
  "workers": 2,
  "max-in-flight": 16,
  "max-streams": 8,
  "max-in-flight-bytes": 268435456,
  "max-connection-age-s": 300.5,
  "inline-frame-subpixels": -1,
  "max-message-bytes": 67108864,
  "max-cadzow-pixel-iterations": 983040,
  "grace-period-s": 10,
  "log-level": "debug",
  "log-format": "json"
})");
  seeds.Write("server_options", "tls.json", R"({
  "tls_cert": "/etc/tof/server.pem", "tls_key": "/etc/tof/server.key",
  "tls-client-ca": ["/etc/tof/ca.pem"], "calibration-store-file": "/run/store"
})");
}

void WriteNpySeeds(const SeedWriter& seeds) {
  const auto bytes = [](const std::vector<std::byte>& b) {
    return std::string(reinterpret_cast<const char*>(b.data()), b.size());
  };
  const std::vector<float> f32 = {0.5f, -1.0f, 7.5f, 1e-3f, 3.0f, 2.0f};
  const std::vector<double> f64 = {1.0, 2.5, -3.25};
  const std::vector<std::uint8_t> u8 = {0, 1, 255, 7};
  const std::vector<std::complex<double>> c128 = {{1, -1}, {0.5, 2}};
  const auto as_bytes = [](const auto& v) {
    return std::span<const std::byte>(
        reinterpret_cast<const std::byte*>(v.data()), v.size() * sizeof(v[0]));
  };
  const std::vector<std::int64_t> shape_f32 = {1, 2, 3};
  const std::vector<std::int64_t> shape_f64 = {3};
  const std::vector<std::int64_t> shape_u8 = {2, 2};
  const std::vector<std::int64_t> shape_c128 = {2};
  const std::vector<std::int64_t> scalar = {};
  const std::vector<std::int64_t> empty = {0, 4};
  const std::string v1_f32 =
      bytes(Must(tof::io::SerializeNpy(
                     tof::io::NpyDtype::kFloat32, shape_f32, as_bytes(f32)),
                 "npy"));
  seeds.Write("npy", "float32-3d.npy", v1_f32);
  seeds.Write(
      "npy",
      "float64-1d.npy",
      bytes(Must(tof::io::SerializeNpy(
                     tof::io::NpyDtype::kFloat64, shape_f64, as_bytes(f64)),
                 "npy")));
  seeds.Write("npy",
              "uint8-2d.npy",
              bytes(Must(tof::io::SerializeNpy(
                             tof::io::NpyDtype::kUint8, shape_u8, as_bytes(u8)),
                         "npy")));
  seeds.Write("npy",
              "complex128-1d.npy",
              bytes(Must(tof::io::SerializeNpy(tof::io::NpyDtype::kComplex128,
                                               shape_c128,
                                               as_bytes(c128)),
                         "npy")));
  seeds.Write(
      "npy",
      "float64-scalar.npy",
      bytes(Must(tof::io::SerializeNpy(tof::io::NpyDtype::kFloat64,
                                       scalar,
                                       as_bytes(std::vector<double>{4.0})),
                 "npy")));
  seeds.Write(
      "npy",
      "float32-empty.npy",
      bytes(Must(tof::io::SerializeNpy(tof::io::NpyDtype::kFloat32, empty, {}),
                 "npy")));
  // Versions 2.0 and 3.0: the same header with a 4-byte length.
  const std::uint16_t header_len = static_cast<std::uint8_t>(v1_f32[8]) |
                                   (static_cast<std::uint8_t>(v1_f32[9]) << 8);
  for (const char major : {'\x02', '\x03'}) {
    std::string v = v1_f32.substr(0, 6);
    v += major;
    v += '\0';
    v += std::string(1, static_cast<char>(header_len & 0xff)) +
         static_cast<char>(header_len >> 8) + '\0' + '\0';
    v += v1_f32.substr(10);
    seeds.Write(
        "npy", std::string("float32-v") + (major == 2 ? "2" : "3") + ".npy", v);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::strcmp(argv[1], "--help") == 0 ||
      std::strcmp(argv[1], "-h") == 0) {
    std::printf(
        "Usage: %s [--help] OUT_DIR\n"
        "Writes the seed corpus of each fuzz target of tests/fuzz to\n"
        "OUT_DIR/<target>/ (reconstruct_stream, reconstruct_frame,\n"
        "calibration, build_from_sweep, server_options, npy, recording).\n",
        argv[0]);
    return argc == 2 ? 0 : 2;
  }
  const SeedWriter seeds{fs::path(argv[1])};
  WriteReconstructionSeeds(seeds);
  WriteCalibrationSeeds(seeds);
  WriteServerOptionsSeeds(seeds);
  WriteNpySeeds(seeds);
  std::printf("tof-fuzz-seeds: wrote the seeds to %s\n", argv[1]);
  return 0;
}
