// tof-soak-driver: the client side of scripts/soak.sh. For --duration-s it
// keeps 16 Reconstruct streams busy against one server with mixed frame
// sizes, methods and refinements, about 1 % malformed frames, random client
// cancels and deadlines, a calibration write every few seconds, and one
// stream that sends but never reads its results. Prints a line every
// --report-s and a summary; exits 1 when a frame was lost: sent on a stream
// that ended OK (or with a per-frame error only) and never answered. Frames
// whose stream the driver itself cancelled or let run out of time are
// counted apart, not as lost.

#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "tof/client/channel.h"
#include "tof/client/simulated_camera.h"
#include "tof/client/stream_options.h"
#include "tof/v1/calibration.grpc.pb.h"
#include "tof/v1/reconstruction.grpc.pb.h"
#include "tof/wire/calibration_codec.h"

namespace {

using Clock = std::chrono::steady_clock;
using tof::client::SimulatedCamera;

struct Counters {
  std::atomic<std::uint64_t> streams{0};
  std::atomic<std::uint64_t> sent{0};
  std::atomic<std::uint64_t> ok{0};
  std::atomic<std::uint64_t> frame_errors{0};  // per-frame error results
  std::atomic<std::uint64_t> malformed_sent{0};
  std::atomic<std::uint64_t> client_abandoned{
      0};  // unanswered, stream cancelled by us
  std::atomic<std::uint64_t> lost{0};
  std::atomic<std::uint64_t> cancels{0};
  std::atomic<std::uint64_t> deadlines{0};
  std::atomic<std::uint64_t> stream_failures{0};  // unexpected stream status
  std::atomic<std::uint64_t> calibration_writes{0};
  std::atomic<std::uint64_t> calibration_failures{0};
};

struct Shape {
  int rows, cols;
  std::vector<tof::v1::ReconstructRequest> frames;  // prerendered
  tof::v1::StreamConfig config_mp, config_idft, config_baseline, config_sc;
};

bool Build(int rows, int cols, Shape* out) {
  tof::client::SimulationOptions sim;
  sim.rows = rows;
  sim.cols = cols;
  auto camera = SimulatedCamera::Create(sim);
  if (!camera.ok()) {
    std::fprintf(stderr, "soak: %s\n", camera.status().ToString().c_str());
    return false;
  }
  out->rows = rows;
  out->cols = cols;
  for (int k = 0; k < 4; ++k) {
    tof::v1::ReconstructRequest r;
    if (!camera->RenderFrame(k, 0.0, r.mutable_frame()).ok()) return false;
    out->frames.push_back(std::move(r));
  }
  auto make = [&](const char* method,
                  const char* refine,
                  tof::v1::StreamConfig* c) {
    tof::client::ReconstructionOptions o;
    o.method = method;
    o.refine = refine;
    o.max_paths = std::string(method) == "baseline" ? 1 : 2;
    if (std::string(refine) == "sc") o.calibration_id = "soak";
    auto config =
        tof::client::MakeStreamConfig(o, camera->sensor().config(), "soak");
    if (!config.ok()) {
      std::fprintf(stderr, "soak: %s\n", config.status().ToString().c_str());
      return false;
    }
    *c = *config;
    return true;
  };
  return make("matrix-pencil", "", &out->config_mp) &&
         make("idft", "", &out->config_idft) &&
         make("baseline", "", &out->config_baseline) &&
         make("matrix-pencil", "sc", &out->config_sc);
}

// One stream: a random config and frame count; may be cancelled or given a
// short deadline.
void RunStream(tof::v1::Reconstruction::Stub& stub,
               const Shape& shape,
               std::mt19937_64& rng,
               Counters& c) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double pick = u(rng);
  const tof::v1::StreamConfig& config = pick < 0.4   ? shape.config_mp
                                        : pick < 0.6 ? shape.config_idft
                                        : pick < 0.8 ? shape.config_baseline
                                                     : shape.config_sc;
  const int frames = 5 + static_cast<int>(u(rng) * 40);
  const bool cancel = u(rng) < 0.1;
  const int cancel_after = static_cast<int>(u(rng) * frames);
  const bool deadline = !cancel && u(rng) < 0.1;
  grpc::ClientContext context;
  if (deadline) {
    context.set_deadline(
        std::chrono::system_clock::now() +
        std::chrono::milliseconds(50 + static_cast<int>(u(rng) * 400)));
  }
  auto stream = stub.Reconstruct(&context);
  ++c.streams;
  tof::v1::ReconstructRequest first;
  *first.mutable_config() = config;
  if (!stream->Write(first)) {
    const grpc::Status status = stream->Finish();
    if (deadline &&
        status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
      ++c.deadlines;
      return;
    }
    ++c.stream_failures;
    std::fprintf(stderr,
                 "soak: stream refused its config: %d: %s\n",
                 status.error_code(),
                 status.error_message().c_str());
    return;
  }
  std::atomic<std::uint64_t> sent{0};
  std::atomic<bool> cancelled{false};
  std::thread writer([&] {
    std::mt19937_64 local(rng());
    for (int i = 0; i < frames; ++i) {
      tof::v1::ReconstructRequest r = shape.frames[i % shape.frames.size()];
      r.mutable_frame()->set_frame_id(static_cast<std::uint64_t>(i));
      if (std::uniform_real_distribution<double>(0, 1)(local) < 0.01) {
        // Samples one byte short: a per-frame INVALID_ARGUMENT.
        std::string* data =
            r.mutable_frame()->mutable_samples()->mutable_data();
        if (!data->empty()) data->pop_back();
        ++c.malformed_sent;
      }
      if (cancel && i == cancel_after) {
        cancelled = true;
        context.TryCancel();
        break;
      }
      if (!stream->Write(r)) break;
      ++sent;
      std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(
          std::uniform_real_distribution<double>(0, 1)(local) * 20)));
    }
    stream->WritesDone();
  });
  std::uint64_t answered = 0;
  tof::v1::DepthResult result;
  while (stream->Read(&result)) {
    ++answered;
    if (result.status_code() == 0) {
      ++c.ok;
    } else {
      ++c.frame_errors;
    }
  }
  writer.join();
  const grpc::Status status = stream->Finish();
  c.sent += sent;
  const std::uint64_t unanswered = sent - std::min(sent.load(), answered);
  if (cancelled) {
    ++c.cancels;
    c.client_abandoned += unanswered;
  } else if (deadline &&
             status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    ++c.deadlines;
    c.client_abandoned += unanswered;
  } else if (!status.ok()) {
    ++c.stream_failures;
    c.lost += unanswered;
    std::fprintf(stderr,
                 "soak: stream ended with %d: %s\n",
                 status.error_code(),
                 status.error_message().c_str());
  } else {
    c.lost += unanswered;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "tof-soak-driver: mixed, faulty client load for scripts/soak.sh"};
  std::string target = "127.0.0.1:50051";
  std::string token_file;
  double duration_s = 60;
  double report_s = 10;
  app.add_option("--target", target, "tof-server host:port")
      ->capture_default_str();
  app.add_option(
         "--token-file", token_file, "bearer token for calibration writes")
      ->required();
  app.add_option("--duration-s", duration_s, "how long to run")
      ->capture_default_str();
  app.add_option("--report-s", report_s, "progress line period")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  tof::client::ChannelOptions channel_options;
  channel_options.target = target;
  auto channel = tof::client::MakeChannel(channel_options);
  auto token = tof::client::LoadBearerToken(token_file);
  if (!channel.ok() || !token.ok()) {
    std::fprintf(
        stderr,
        "soak: %s\n",
        (!channel.ok() ? channel.status() : token.status()).ToString().c_str());
    return 2;
  }
  std::vector<Shape> shapes(4);
  const int sides[] = {64, 96, 128, 256};
  for (int i = 0; i < 4; ++i) {
    if (!Build(sides[i], sides[i], &shapes[i])) {
      std::fprintf(
          stderr, "soak: cannot render %dx%d frames\n", sides[i], sides[i]);
      return 2;
    }
  }
  auto stub = tof::v1::Reconstruction::NewStub(*channel);
  auto calib = tof::v1::CalibrationService::NewStub(*channel);
  Counters c;
  std::atomic<bool> stop{false};
  const Clock::time_point start = Clock::now();

  auto write_calibration = [&](int tag) {
    tof::CalibrationData data;
    data.id = "soak";
    data.compensation =
        tof::PhasorMatrix::Identity(16, 16) * std::polar(1.0, 1e-3 * tag);
    tof::v1::PutCalibrationRequest request;
    tof::wire::CalibrationToProto(data, request.mutable_calibration());
    grpc::ClientContext context;
    tof::client::AddBearerToken(*token, &context);
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::seconds(10));
    tof::v1::Calibration stored;
    if (calib->PutCalibration(&context, request, &stored).ok()) {
      ++c.calibration_writes;
    } else {
      ++c.calibration_failures;
    }
  };
  write_calibration(0);  // before the streams that use it

  std::vector<std::thread> threads;
  for (int w = 0; w < 16; ++w) {
    threads.emplace_back([&, w] {
      std::mt19937_64 rng(1000 + w);
      while (!stop) RunStream(*stub, shapes[w % shapes.size()], rng, c);
    });
  }
  threads.emplace_back([&] {
    for (int tag = 1; !stop; ++tag) {
      for (int i = 0; i < 30 && !stop; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
      if (!stop) write_calibration(tag);
    }
  });
  // The stream that never reads: its writes block once flow control is
  // full; it is cancelled at the end.
  grpc::ClientContext never_reads_context;
  auto never_reads = stub->Reconstruct(&never_reads_context);
  std::thread never_reader([&] {
    tof::v1::ReconstructRequest first;
    *first.mutable_config() = shapes[3].config_mp;
    if (!never_reads->Write(first)) return;
    for (std::uint64_t i = 0; !stop; ++i) {
      tof::v1::ReconstructRequest r = shapes[3].frames[i % 4];
      r.mutable_frame()->set_frame_id(i);
      if (!never_reads->Write(r)) return;
    }
  });

  for (double next = report_s;; next += report_s) {
    std::this_thread::sleep_until(start +
                                  std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(next)));
    const double t =
        std::chrono::duration<double>(Clock::now() - start).count();
    std::printf(
        "soak t=%.0fs streams=%llu sent=%llu ok=%llu frame_errors=%llu "
        "lost=%llu "
        "cancels=%llu deadlines=%llu calibration_writes=%llu\n",
        t,
        (unsigned long long)c.streams,
        (unsigned long long)c.sent,
        (unsigned long long)c.ok,
        (unsigned long long)c.frame_errors,
        (unsigned long long)c.lost,
        (unsigned long long)c.cancels,
        (unsigned long long)c.deadlines,
        (unsigned long long)c.calibration_writes);
    std::fflush(stdout);
    if (t >= duration_s) break;
  }
  stop = true;
  for (auto& t : threads) t.join();
  never_reads_context.TryCancel();
  never_reader.join();
  never_reads->Finish();

  std::printf(
      "soak summary streams=%llu sent=%llu ok=%llu frame_errors=%llu "
      "malformed_sent=%llu lost=%llu abandoned_by_client=%llu cancels=%llu "
      "deadlines=%llu stream_failures=%llu calibration_writes=%llu "
      "calibration_failures=%llu\n",
      (unsigned long long)c.streams,
      (unsigned long long)c.sent,
      (unsigned long long)c.ok,
      (unsigned long long)c.frame_errors,
      (unsigned long long)c.malformed_sent,
      (unsigned long long)c.lost,
      (unsigned long long)c.client_abandoned,
      (unsigned long long)c.cancels,
      (unsigned long long)c.deadlines,
      (unsigned long long)c.stream_failures,
      (unsigned long long)c.calibration_writes,
      (unsigned long long)c.calibration_failures);
  const bool clean = c.lost == 0 && c.stream_failures == 0 &&
                     c.calibration_failures == 0 && c.ok > 0 &&
                     c.frame_errors <= c.malformed_sent;
  return clean ? 0 : 1;
}
