// tof-accuracy: regenerates the accuracy tables (paper Tables I, II, III, V;
// Figs. 10, 12, 13) and the Cramer-Rao comparison, writing CSV files and a
// markdown fragment per experiment into --out-dir.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "tof/accuracy/experiment.h"
#include "tof/accuracy/ideal_experiments.h"
#include "tof/accuracy/sim_bench.h"
#include "tof/accuracy/sim_experiments.h"

namespace {

using tof::Status;
using tof::StatusOr;
using tof::accuracy::ExperimentResult;

struct Settings {
  std::string out_dir = "accuracy-out";
  bool quick = false;
  std::optional<std::uint64_t> seed;
  int trials = 0;  // 0 = the experiment's default
  int frames = 0;  // 0 = the experiment's default
  std::string transient;
  double bin_width_ps = 33.33;
  double transient_scale = 1.0;
  int max_paths = 2;
  double max_depth_m = 7.5;
};

class Runner {
 public:
  Runner(const Settings& s, std::string command)
      : s_(s), command_(std::move(command)) {}

  Status Emit(const StatusOr<ExperimentResult>& result) {
    if (!result.ok()) return result.status();
    TOF_RETURN_IF_ERROR(
        tof::accuracy::WriteResult(*result, s_.out_dir, command_));
    std::printf("%s", tof::accuracy::ResultMarkdown(*result, command_).c_str());
    std::fflush(stdout);
    return Status::Ok();
  }

  StatusOr<const tof::accuracy::SimBench*> Bench() {
    if (!bench_) {
      auto bench = tof::accuracy::SimBench::Create({});
      if (!bench.ok()) return bench.status();
      bench_.emplace(std::move(*bench));
    }
    return &*bench_;
  }

  Status Efficiency() {
    tof::accuracy::EfficiencyOptions o;
    if (s_.quick) o.trials = 300;
    if (s_.trials > 0) o.trials = s_.trials;
    if (s_.seed) o.seed = *s_.seed;
    return Emit(tof::accuracy::RunEfficiency(o));
  }
  Status Snr() {
    tof::accuracy::SnrSweepOptions o;
    if (s_.quick) {
      o.trials = 60;
      o.snrs_db = {10, 20, 30, 40, 50};
    }
    if (s_.trials > 0) o.trials = s_.trials;
    if (s_.seed) o.seed = *s_.seed;
    return Emit(tof::accuracy::RunSnrSweep(o));
  }
  Status Frequencies() {
    auto bench = Bench();
    if (!bench.ok()) return bench.status();
    tof::accuracy::FrequenciesOptions o;
    if (s_.quick) o.frames = 1;
    if (s_.frames > 0) o.frames = s_.frames;
    if (s_.seed) o.seed = *s_.seed;
    return Emit(tof::accuracy::RunFrequencies(**bench, o));
  }
  Status Multipath() {
    auto bench = Bench();
    if (!bench.ok()) return bench.status();
    tof::accuracy::MultipathOptions o;
    if (s_.quick) {
      o.frames = 1;
      o.sweep_positions = 50;
      o.one_path_positions = 100;
    }
    if (s_.frames > 0) o.frames = s_.frames;
    if (s_.seed) o.seed = *s_.seed;
    return Emit(tof::accuracy::RunMultipath(**bench, o));
  }
  Status Resolvability() {
    auto bench = Bench();
    if (!bench.ok()) return bench.status();
    tof::accuracy::ResolvabilityOptions o;
    if (s_.quick) {
      o.frames = 2;
      o.ratio_positions = 30;
    }
    if (s_.frames > 0) o.frames = s_.frames;
    if (s_.seed) o.seed = *s_.seed;
    return Emit(tof::accuracy::RunResolvability(**bench, o));
  }
  Status Timing() {
    auto bench = Bench();
    if (!bench.ok()) return bench.status();
    tof::accuracy::TimingOptions o;
    if (s_.quick) o.frames = 1;
    if (s_.frames > 0) o.frames = s_.frames;
    if (s_.seed) o.seed = *s_.seed;
    return Emit(tof::accuracy::RunTiming(**bench, o));
  }
  Status Percentile() {
    auto bench = Bench();
    if (!bench.ok()) return bench.status();
    tof::accuracy::PercentileOptions o;
    o.transient_npy = s_.transient;
    o.bin_width_s = s_.bin_width_ps * 1e-12;
    o.transient_scale = s_.transient_scale;
    o.max_paths = s_.max_paths;
    o.max_depth_m = s_.max_depth_m;
    if (s_.quick) {
      o.macro_rows = 24;
      o.macro_cols = 32;
    }
    if (s_.seed) o.seed = *s_.seed;
    return Emit(tof::accuracy::RunPercentile(**bench, o));
  }
  Status All() {
    for (auto step : {&Runner::Efficiency,
                      &Runner::Snr,
                      &Runner::Frequencies,
                      &Runner::Multipath,
                      &Runner::Resolvability,
                      &Runner::Timing,
                      &Runner::Percentile}) {
      TOF_RETURN_IF_ERROR((this->*step)());
    }
    return Status::Ok();
  }

 private:
  const Settings& s_;
  std::string command_;
  std::optional<tof::accuracy::SimBench> bench_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "tof-accuracy: Monte Carlo accuracy experiments. Each subcommand "
      "writes <name>.md (a markdown fragment for docs/accuracy.md) and one "
      "CSV per table into --out-dir, and prints the fragment."};
  app.require_subcommand(1);
  Settings s;
  app.add_option(
         "--out-dir", s.out_dir, "Directory for CSV and markdown output")
      ->capture_default_str();
  app.add_flag(
      "--quick", s.quick, "Fewer trials (the variants the accuracy tests use)");
  std::uint64_t seed = 0;
  auto* seed_opt = app.add_option(
      "--seed", seed, "Random seed (default: each experiment's own)");
  app.add_option("--trials",
                 s.trials,
                 "Monte Carlo trials per case (ideal-model experiments)")
      ->check(CLI::PositiveNumber);
  app.add_option("--frames",
                 s.frames,
                 "Noise realisations per geometry (simulator experiments)")
      ->check(CLI::PositiveNumber);

  app.add_subcommand("efficiency",
                     "RMSE / Cramer-Rao bound: pencil vs. polished pencil");
  app.add_subcommand("snr", "Fig. 13: RMSE versus SNR for N = 2, 4, 8, 16");
  app.add_subcommand("frequencies",
                     "Table I: RMSE versus number of frequencies");
  app.add_subcommand("multipath",
                     "Tables II and III: one, two, three paths, refinements");
  app.add_subcommand("resolvability",
                     "Fig. 10: smallest separation and amplitude ratio");
  app.add_subcommand("timing", "Fig. 12: MAE versus compute time");
  auto* percentile = app.add_subcommand(
      "percentile",
      "Table V: percentile MAE on the corner scene or a .npy cube");
  percentile
      ->add_option("--transient",
                   s.transient,
                   "Transient cube .npy (rows, cols, bins); default: the "
                   "built-in corner scene")
      ->check(CLI::ExistingFile);
  percentile
      ->add_option("--bin-width-ps", s.bin_width_ps, "Transient bin width, ps")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  percentile
      ->add_option(
          "--scale", s.transient_scale, "Multiplier on the transient values")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  percentile
      ->add_option("--max-paths",
                   s.max_paths,
                   "Paths fitted per pixel (the strongest is reported)")
      ->capture_default_str()
      ->check(CLI::Range(1, 8));
  percentile
      ->add_option("--max-depth",
                   s.max_depth_m,
                   "Mask pixels whose true depth exceeds this, m")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_subcommand("all", "Every experiment above, in order");
  CLI11_PARSE(app, argc, argv);
  if (*seed_opt) s.seed = seed;

  std::error_code ec;
  std::filesystem::create_directories(s.out_dir, ec);
  if (ec) {
    std::fprintf(stderr,
                 "tof-accuracy: cannot create --out-dir '%s': %s\n",
                 s.out_dir.c_str(),
                 ec.message().c_str());
    return 2;
  }
  // The command as documented: program name without its directory, and
  // --out-dir left out (it only says where the files went).
  std::string command = "tof-accuracy";
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--out-dir") {
      ++i;
      continue;
    }
    if (arg.rfind("--out-dir=", 0) == 0) continue;
    command += " " + arg;
  }
  Runner runner(s, command);
  const std::string name = app.get_subcommands().front()->get_name();
  const std::vector<std::pair<std::string, std::function<Status()>>> table = {
      {"efficiency", [&] { return runner.Efficiency(); }},
      {"snr", [&] { return runner.Snr(); }},
      {"frequencies", [&] { return runner.Frequencies(); }},
      {"multipath", [&] { return runner.Multipath(); }},
      {"resolvability", [&] { return runner.Resolvability(); }},
      {"timing", [&] { return runner.Timing(); }},
      {"percentile", [&] { return runner.Percentile(); }},
      {"all", [&] { return runner.All(); }},
  };
  for (const auto& [n, fn] : table) {
    if (n != name) continue;
    const Status status = fn();
    if (!status.ok()) {
      std::fprintf(stderr,
                   "tof-accuracy %s: %s\n",
                   name.c_str(),
                   status.ToString().c_str());
      return 1;
    }
    return 0;
  }
  return 2;
}
