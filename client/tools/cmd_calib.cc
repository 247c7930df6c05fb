// tof-client calib put|get|list|delete|build: the CalibrationService.

#include <cstdio>
#include <ctime>
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "sim_flags.h"
#include "tof/client/calibration_sweep.h"
#include "tof/client/message_file.h"
#include "tof/v1/calibration.grpc.pb.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"

namespace tof::client::cli {
namespace {

constexpr double kDefaultCallDeadlineS = 30.0;

struct CalibrationCall {
  std::unique_ptr<tof::v1::CalibrationService::Stub> stub;
  grpc::ClientContext context;
};

// Connects, loads the token when `write` and prepares the context. Null
// (with the error printed and *exit_code set) on failure.
std::unique_ptr<CalibrationCall> Prepare(const ConnectionFlags& connection,
                                         bool write,
                                         int* exit_code) {
  auto channel = ConnectOrPrint(connection);
  if (!channel) {
    *exit_code = kExitBadInput;
    return nullptr;
  }
  auto call = std::make_unique<CalibrationCall>();
  call->stub = tof::v1::CalibrationService::NewStub(channel);
  SetDeadline(EffectiveDeadline(connection, kDefaultCallDeadlineS),
              &call->context);
  if (write) {
    StatusOr<std::string> token = LoadBearerToken(connection.token_file);
    if (!token.ok()) {
      PrintError(token.status());
      *exit_code = kExitBadInput;
      return nullptr;
    }
    AddBearerToken(*token, &call->context);
  }
  return call;
}

int ReportRpcFailure(const std::string& what, const grpc::Status& status) {
  PrintError(what + " failed: " + GrpcStatusToString(status));
  if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED ||
      status.error_code() == grpc::StatusCode::PERMISSION_DENIED) {
    PrintError(
        "calibration writes need a bearer token: --token-file FILE or "
        "env TOF_TOKEN");
  }
  return kExitFailure;
}

void PrintCalibrationLine(const tof::v1::Calibration& c) {
  std::cout << "calibration id=" << c.id() << " version=" << c.version()
            << " sensor_id=" << c.sensor_id()
            << " create_time_ns=" << c.create_time_ns()
            << " irf=" << !wire::IsAbsent(c.irf_gains())
            << " sc=" << !wire::IsAbsent(c.compensation())
            << " pdf_sc=" << !wire::IsAbsent(c.pdf_compensation()) << "\n";
}

std::string FormatTime(std::int64_t ns) {
  const std::time_t seconds = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

void AddPut(CLI::App* calib, ConnectionFlags* connection, int* exit_code) {
  auto* cmd = calib->add_subcommand(
      "put", "Upload a Calibration from a file (binary, or JSON if *.json)");
  struct Flags {
    std::string file;
    std::string id;
    std::string sensor_id;
  };
  auto flags = std::make_shared<Flags>();
  cmd->add_option("file", flags->file, "Calibration file")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option(
      "--id", flags->id, "Store under this id (overrides the file)");
  cmd->add_option(
      "--sensor-id", flags->sensor_id, "Set sensor_id (overrides the file)");
  cmd->callback([=] {
    tof::v1::PutCalibrationRequest request;
    Status read = ReadMessageFile(flags->file, request.mutable_calibration());
    if (!read.ok()) {
      PrintError(read);
      *exit_code = kExitBadInput;
      return;
    }
    tof::v1::Calibration& c = *request.mutable_calibration();
    if (!flags->id.empty()) c.set_id(flags->id);
    if (!flags->sensor_id.empty()) c.set_sensor_id(flags->sensor_id);
    // Check locally first so that the error names the file's field.
    Status id_ok = wire::ValidateCalibrationId(c.id(), "calibration.id");
    StatusOr<CalibrationData> data = wire::CalibrationFromProto(c);
    if (!id_ok.ok() || !data.ok()) {
      PrintError(flags->file + ": " +
                 (id_ok.ok() ? data.status() : id_ok).ToString());
      *exit_code = kExitBadInput;
      return;
    }
    auto call = Prepare(*connection, /*write=*/true, exit_code);
    if (!call) return;
    tof::v1::Calibration stored;
    grpc::Status status =
        call->stub->PutCalibration(&call->context, request, &stored);
    if (!status.ok()) {
      *exit_code = ReportRpcFailure("PutCalibration", status);
      return;
    }
    PrintCalibrationLine(stored);
    *exit_code = kExitOk;
  });
}

void AddGet(CLI::App* calib, ConnectionFlags* connection, int* exit_code) {
  auto* cmd = calib->add_subcommand(
      "get", "Fetch a Calibration; print it as JSON or save it (--out)");
  struct Flags {
    std::string id;
    std::uint32_t version = 0;
    std::string out;
  };
  auto flags = std::make_shared<Flags>();
  cmd->add_option("id", flags->id, "Calibration id")->required();
  cmd->add_option("--version", flags->version, "Version (0 = latest)")
      ->capture_default_str();
  cmd->add_option(
      "--out", flags->out, "Write to this file (JSON if *.json, else binary)");
  cmd->callback([=] {
    auto call = Prepare(*connection, /*write=*/false, exit_code);
    if (!call) return;
    tof::v1::GetCalibrationRequest request;
    request.set_id(flags->id);
    request.set_version(flags->version);
    tof::v1::Calibration c;
    grpc::Status status =
        call->stub->GetCalibration(&call->context, request, &c);
    if (!status.ok()) {
      *exit_code = ReportRpcFailure("GetCalibration", status);
      return;
    }
    if (flags->out.empty()) {
      std::cout << MessageToJson(c);
    } else {
      Status written = WriteMessageFile(flags->out, c);
      if (!written.ok()) {
        PrintError(written);
        *exit_code = kExitFailure;
        return;
      }
      PrintCalibrationLine(c);
      std::cout << "wrote " << flags->out << "\n";
    }
    *exit_code = kExitOk;
  });
}

void AddList(CLI::App* calib, ConnectionFlags* connection, int* exit_code) {
  auto* cmd = calib->add_subcommand("list", "List stored calibrations");
  auto id = std::make_shared<std::string>();
  cmd->add_option("--id", *id, "Only this id (default: all)");
  cmd->callback([=] {
    auto call = Prepare(*connection, /*write=*/false, exit_code);
    if (!call) return;
    tof::v1::ListCalibrationsRequest request;
    request.set_id(*id);
    tof::v1::ListCalibrationsResponse response;
    grpc::Status status =
        call->stub->ListCalibrations(&call->context, request, &response);
    if (!status.ok()) {
      *exit_code = ReportRpcFailure("ListCalibrations", status);
      return;
    }
    for (const auto& s : response.calibrations()) {
      std::cout << "calibration id=" << s.id() << " version=" << s.version()
                << " sensor_id=" << s.sensor_id()
                << " created=" << FormatTime(s.create_time_ns())
                << " irf=" << s.has_irf_gains()
                << " sc=" << s.has_compensation()
                << " pdf_sc=" << s.has_pdf_compensation() << "\n";
    }
    std::cout << "calibrations count=" << response.calibrations_size() << "\n";
    *exit_code = kExitOk;
  });
}

void AddDelete(CLI::App* calib, ConnectionFlags* connection, int* exit_code) {
  auto* cmd = calib->add_subcommand("delete", "Delete a calibration");
  struct Flags {
    std::string id;
    std::uint32_t version = 0;
  };
  auto flags = std::make_shared<Flags>();
  cmd->add_option("id", flags->id, "Calibration id")->required();
  cmd->add_option(
         "--version", flags->version, "Version to delete (0 = every version)")
      ->capture_default_str();
  cmd->callback([=] {
    auto call = Prepare(*connection, /*write=*/true, exit_code);
    if (!call) return;
    tof::v1::DeleteCalibrationRequest request;
    request.set_id(flags->id);
    request.set_version(flags->version);
    tof::v1::DeleteCalibrationResponse response;
    grpc::Status status =
        call->stub->DeleteCalibration(&call->context, request, &response);
    if (!status.ok()) {
      *exit_code = ReportRpcFailure("DeleteCalibration", status);
      return;
    }
    std::cout << "deleted id=" << flags->id
              << " versions=" << response.deleted() << "\n";
    *exit_code = kExitOk;
  });
}

void AddBuild(CLI::App* calib, ConnectionFlags* connection, int* exit_code) {
  auto* cmd = calib->add_subcommand(
      "build",
      "Build a calibration on the server from a sweep (BuildFromSweep): "
      "simulated with sensor-sim, or loaded from .npy files");
  auto flags = std::make_shared<SweepRequestOptions>();
  AddSweepOptions(cmd, flags.get());
  cmd->callback([=] {
    StatusOr<tof::v1::BuildFromSweepRequest> request =
        MakeBuildFromSweepRequest(*flags);
    if (!request.ok()) {
      PrintError(request.status());
      *exit_code = kExitBadInput;
      return;
    }
    auto call = Prepare(*connection, /*write=*/true, exit_code);
    if (!call) return;
    tof::v1::Calibration stored;
    grpc::Status status =
        call->stub->BuildFromSweep(&call->context, *request, &stored);
    if (!status.ok()) {
      *exit_code = ReportRpcFailure("BuildFromSweep", status);
      return;
    }
    PrintCalibrationLine(stored);
    *exit_code = kExitOk;
  });
}

}  // namespace

void AddCalibCommand(CLI::App* app,
                     ConnectionFlags* connection,
                     int* exit_code) {
  auto* calib = app->add_subcommand("calib", "Manage server calibrations");
  calib->require_subcommand(1);
  AddPut(calib, connection, exit_code);
  AddGet(calib, connection, exit_code);
  AddList(calib, connection, exit_code);
  AddDelete(calib, connection, exit_code);
  AddBuild(calib, connection, exit_code);
}

}  // namespace tof::client::cli
