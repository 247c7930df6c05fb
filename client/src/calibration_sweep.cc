#include "tof/client/calibration_sweep.h"

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>

#include "tof/io/npy.h"
#include "tof/irf_calibration.h"
#include "tof/self_compensation.h"
#include "tof/sim/calibration_sweep.h"
#include "tof/units.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"
#include "tof/wire/stream_config.h"

namespace tof::client {
namespace {

struct LoadedSweep {
  std::vector<double> delays_s;
  PhasorMatrix measured;
  std::vector<double> depth_pdf;  // may be empty
};

// The first of `names` that exists in `dir` (tof-sim writes the
// "sweep_"-prefixed names), or "" when none does.
std::string FindInDir(const std::string& dir,
                      std::initializer_list<const char*> names) {
  for (const char* name : names) {
    const std::string path = dir + "/" + name;
    if (std::filesystem::exists(path)) return path;
  }
  return "";
}

StatusOr<LoadedSweep> LoadSweepDir(const std::string& dir, int frequencies) {
  LoadedSweep out;
  const std::string delays_path =
      FindInDir(dir, {"sweep_delays_s.npy", "delays_s.npy"});
  const std::string measured_path =
      FindInDir(dir, {"sweep_measured.npy", "measured.npy"});
  if (delays_path.empty() || measured_path.empty()) {
    return InvalidArgument("--sweep-dir " + dir +
                           ": needs sweep_delays_s.npy and sweep_measured.npy "
                           "(as tof-sim sweep writes them)");
  }
  StatusOr<io::NpyArray> delays = io::ReadNpy(delays_path);
  if (!delays.ok()) return delays.status();
  if (delays->dtype != io::NpyDtype::kFloat64 || delays->shape.size() != 1) {
    return InvalidArgument(delays_path + ": expected float64 [eta], got " +
                           io::NpyDtypeName(delays->dtype) + " " +
                           io::ShapeToString(delays->shape));
  }
  const auto d = delays->view<double>();
  out.delays_s.assign(d.begin(), d.end());
  const auto eta = static_cast<std::int64_t>(out.delays_s.size());

  StatusOr<io::NpyArray> measured = io::ReadNpy(measured_path);
  if (!measured.ok()) return measured.status();
  if (measured->dtype != io::NpyDtype::kComplex128 ||
      measured->shape.size() != 2 || measured->shape[0] != frequencies ||
      measured->shape[1] != eta) {
    return InvalidArgument(measured_path + ": expected complex128 (" +
                           std::to_string(frequencies) + ", " +
                           std::to_string(eta) + "), got " +
                           io::NpyDtypeName(measured->dtype) + " " +
                           io::ShapeToString(measured->shape));
  }
  const auto m = measured->view<std::complex<double>>();
  out.measured.resize(frequencies, eta);
  for (int l = 0; l < frequencies; ++l) {
    for (std::int64_t k = 0; k < eta; ++k) {
      out.measured(l, k) = m[l * eta + k];
    }
  }
  const std::string pdf_path =
      FindInDir(dir, {"sweep_depth_pdf.npy", "depth_pdf.npy"});
  if (!pdf_path.empty()) {
    StatusOr<io::NpyArray> pdf = io::ReadNpy(pdf_path);
    if (!pdf.ok()) return pdf.status();
    StatusOr<std::vector<double>> values = io::NpyToFloat64(*pdf);
    if (!values.ok()) return values.status();
    if (static_cast<std::int64_t>(values->size()) != eta) {
      return InvalidArgument(pdf_path + ": " + std::to_string(values->size()) +
                             " values for " + std::to_string(eta) + " delays");
    }
    out.depth_pdf = std::move(*values);
  }
  return out;
}

}  // namespace

StatusOr<PhasorVector> IrfGainsFromSweep(const FrequencyPlan& plan,
                                         const PhasorMatrix& measured,
                                         const std::vector<double>& delays_s,
                                         double target_amplitude) {
  if (measured.rows() != plan.size() ||
      measured.cols() != static_cast<Eigen::Index>(delays_s.size()) ||
      delays_s.empty()) {
    return InvalidArgument(
        "sweep: measured is " + std::to_string(measured.rows()) + " x " +
        std::to_string(measured.cols()) + ", expected " +
        std::to_string(plan.size()) + " x " + std::to_string(delays_s.size()));
  }
  if (!(target_amplitude > 0) || !std::isfinite(target_amplitude)) {
    return InvalidArgument("sweep: target amplitude must be positive");
  }
  if (!measured.allFinite()) {
    return InvalidArgument("sweep: measured holds NaN or Inf");
  }
  const PhasorMatrix ideal = IdealSensingMatrix(plan, delays_s);
  PhasorVector gains =
      (measured.array() * ideal.array().conjugate()).rowwise().mean() /
      target_amplitude;
  TOF_RETURN_IF_ERROR(ValidateIrfGains(gains, plan.size()));
  return gains;
}

StatusOr<std::vector<double>> DepthPdfOnDelays(
    const sim::GroundTruth& truth,
    const std::vector<double>& delays_s,
    double period_s,
    int min_support) {
  if (delays_s.size() < 2) {
    return InvalidArgument("depth PDF: the sweep has fewer than 2 delays");
  }
  std::vector<double> pdf(delays_s.size(), 0.0);
  double total = 0;
  for (float depth : truth.depth_m) {
    if (std::isnan(depth)) continue;
    double t = DepthToDelay(depth);
    std::size_t best = 0;
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < delays_s.size(); ++k) {
      double distance = std::abs(t - delays_s[k]);
      if (period_s > 0) {
        distance = std::fmod(distance, period_s);
        distance = std::min(distance, period_s - distance);
      }
      if (distance < best_distance) {
        best_distance = distance;
        best = k;
      }
    }
    pdf[best] += 1.0;
    total += 1.0;
  }
  if (total == 0) {
    return InvalidArgument("depth PDF: the scene's ground truth has no path");
  }
  int support = 0;
  for (double& p : pdf) {
    p /= total;
    if (p >= kPdfMaskThreshold) ++support;
  }
  if (support < min_support) {
    return InvalidArgument(
        "depth PDF: the scene's depths cover " + std::to_string(support) +
        " sweep delays, fewer than the " + std::to_string(min_support) +
        " frequencies PDF-SC needs; use --kind sc or a scene with more depths");
  }
  return pdf;
}

StatusOr<tof::v1::BuildFromSweepRequest> MakeBuildFromSweepRequest(
    const SweepRequestOptions& options) {
  TOF_RETURN_IF_ERROR(wire::ValidateCalibrationId(options.id, "--id"));
  tof::v1::CompensationKind kind;
  if (options.kind == "sc") {
    kind = tof::v1::COMPENSATION_KIND_SC;
  } else if (options.kind == "pdf-sc") {
    kind = tof::v1::COMPENSATION_KIND_PDF_SC;
  } else if (options.kind == "both") {
    kind = tof::v1::COMPENSATION_KIND_BOTH;
  } else {
    return InvalidArgument("--kind '" + options.kind +
                           "' is not one of sc, pdf-sc, both");
  }
  for (const std::string& entry : options.metadata) {
    const auto eq = entry.find('=');
    if (eq == std::string::npos || eq == 0) {
      return InvalidArgument("--meta '" + entry + "' is not key=value");
    }
  }
  if (options.steps < 16 || options.steps > 100000) {
    return InvalidArgument("--steps " + std::to_string(options.steps) +
                           " is not in [16, 100000]");
  }
  if (options.frames_per_step < 1 || options.frames_per_step > 1000) {
    return InvalidArgument("--frames-per-step " +
                           std::to_string(options.frames_per_step) +
                           " is not in [1, 1000]");
  }
  StatusOr<sim::SensorModel> sensor = MakeSensorModel(options.simulation);
  if (!sensor.ok()) return sensor.status();
  const FrequencyPlan& plan = sensor->config().plan;

  LoadedSweep sweep;
  double target_amplitude = 1.0;
  if (!options.sweep_dir.empty()) {
    StatusOr<LoadedSweep> loaded = LoadSweepDir(options.sweep_dir, plan.size());
    if (!loaded.ok()) return loaded.status();
    sweep = std::move(*loaded);
  } else {
    sim::SweepOptions sweep_options;
    sweep_options.steps = options.steps;
    sweep_options.frames_per_step = options.frames_per_step;
    target_amplitude = sweep_options.target_amplitude;
    WorkerPool pool;
    StatusOr<sim::CalibrationSweep> simulated =
        sim::SimulateSweep(*sensor, sweep_options, &pool);
    if (!simulated.ok()) return simulated.status();
    sweep.delays_s = std::move(simulated->delays_s);
    sweep.measured = std::move(simulated->measured);
  }

  tof::v1::BuildFromSweepRequest request;
  request.set_id(options.id);
  request.set_sensor_id(options.sensor_id.empty() ? options.simulation.sensor_id
                                                  : options.sensor_id);
  wire::FrequencyPlanToProto(plan, request.mutable_frequency_plan());
  TOF_RETURN_IF_ERROR(wire::PackFloat64(
      sweep.delays_s, {sweep.delays_s.size()}, request.mutable_delays_s()));
  wire::PackPhasorMatrix(sweep.measured, request.mutable_measured());
  request.set_kind(kind);
  if (kind != tof::v1::COMPENSATION_KIND_SC) {
    if (sweep.depth_pdf.empty()) {
      StatusOr<SimulatedCamera> camera =
          SimulatedCamera::Create(options.simulation);
      if (!camera.ok()) return camera.status();
      StatusOr<std::vector<double>> pdf =
          DepthPdfOnDelays(camera->truth(),
                           sweep.delays_s,
                           sensor->config().period_s(),
                           plan.size());
      if (!pdf.ok()) return pdf.status();
      sweep.depth_pdf = std::move(*pdf);
    }
    TOF_RETURN_IF_ERROR(wire::PackFloat64(sweep.depth_pdf,
                                          {sweep.depth_pdf.size()},
                                          request.mutable_depth_pdf()));
  }
  if (options.irf_gains) {
    StatusOr<PhasorVector> gains = IrfGainsFromSweep(
        plan, sweep.measured, sweep.delays_s, target_amplitude);
    if (!gains.ok()) return gains.status();
    wire::PackPhasorVector(*gains, request.mutable_irf_gains());
  }
  for (const std::string& entry : options.metadata) {
    const auto eq = entry.find('=');
    (*request.mutable_metadata())[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  (*request.mutable_metadata())["source"] =
      options.sweep_dir.empty() ? "tof-client simulated sweep"
                                : "tof-client sweep from " + options.sweep_dir;
  if (options.sweep_dir.empty()) {
    (*request.mutable_metadata())["correlation"] =
        options.simulation.correlation;
    (*request.mutable_metadata())["noise"] = options.simulation.noise;
  }
  return request;
}

}  // namespace tof::client
