// In-process tests of tof-server's CalibrationService: put / get / list /
// delete / build-from-sweep round trips, authorization of writes, and
// streams keeping their calibration snapshot while new versions are written.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "service/server_fixture.h"
#include "tof/self_compensation.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"
#include "tof/wire/depth_result_codec.h"

namespace tof::testing {
namespace {

using Stream =
    grpc::ClientReaderWriter<v1::ReconstructRequest, v1::DepthResult>;

// A smooth, clearly non-trivial instrument response g_l.
std::complex<double> GainA(int l) {
  return std::polar(0.8 + 0.01 * l, 0.3 * l);
}
std::complex<double> GainB(int l) {
  return std::polar(1.2 - 0.02 * l, -0.2 * l);
}

v1::Calibration IrfCalibration(const std::string& id,
                               std::complex<double> (*gain)(int)) {
  CalibrationData data;
  data.id = id;
  data.irf_gains.resize(16);
  for (int i = 0; i < 16; ++i) data.irf_gains(i) = gain(i + 1);
  v1::Calibration proto;
  wire::CalibrationToProto(data, &proto);
  proto.set_sensor_id("cam-" + id);
  return proto;
}

class CalibrationServiceTest : public ::testing::Test {
 protected:
  void SetUp() override { Restart(TestOptions(dir_)); }
  void Restart(const server::ServerOptions& o) {
    server_.reset();
    server_ = StartServer(o);
    ASSERT_NE(server_, nullptr);
    channel_ = Connect(server_->port());
    calibration_ = v1::CalibrationService::NewStub(channel_);
    reconstruction_ = v1::Reconstruction::NewStub(channel_);
  }

  grpc::Status Put(const v1::Calibration& c,
                   v1::Calibration* out,
                   const char* token = kTestToken) {
    grpc::ClientContext context;
    if (token) AddToken(&context, token);
    v1::PutCalibrationRequest request;
    *request.mutable_calibration() = c;
    return calibration_->PutCalibration(&context, request, out);
  }

  TempDir dir_;
  std::unique_ptr<server::TofServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::CalibrationService::Stub> calibration_;
  std::unique_ptr<v1::Reconstruction::Stub> reconstruction_;
};

TEST_F(CalibrationServiceTest, PutGetListDeleteRoundTrip) {
  v1::Calibration stored;
  ASSERT_TRUE(Put(IrfCalibration("lab-1", GainA), &stored).ok());
  EXPECT_EQ(stored.id(), "lab-1");
  EXPECT_EQ(stored.version(), 1u);
  EXPECT_GT(stored.create_time_ns(), 0);
  ASSERT_TRUE(Put(IrfCalibration("lab-1", GainB), &stored).ok());
  EXPECT_EQ(stored.version(), 2u);
  ASSERT_TRUE(Put(IrfCalibration("lab-2", GainA), &stored).ok());
  EXPECT_EQ(server_->metrics().calibrations().Value(), 3);

  {
    grpc::ClientContext context;
    v1::GetCalibrationRequest request;
    request.set_id("lab-1");
    request.set_version(1);
    v1::Calibration got;
    ASSERT_TRUE(calibration_->GetCalibration(&context, request, &got).ok());
    EXPECT_EQ(got.version(), 1u);
    EXPECT_EQ(got.sensor_id(), "cam-lab-1");
    StatusOr<CalibrationData> data = wire::CalibrationFromProto(got);
    ASSERT_TRUE(data.ok());
    EXPECT_NEAR(std::abs(data->irf_gains(4) - GainA(5)), 0, 1e-15);
  }
  {
    grpc::ClientContext context;
    v1::GetCalibrationRequest request;
    request.set_id("lab-1");  // latest
    v1::Calibration got;
    ASSERT_TRUE(calibration_->GetCalibration(&context, request, &got).ok());
    EXPECT_EQ(got.version(), 2u);
  }
  {
    grpc::ClientContext context;
    v1::ListCalibrationsRequest request;
    v1::ListCalibrationsResponse list;
    ASSERT_TRUE(calibration_->ListCalibrations(&context, request, &list).ok());
    ASSERT_EQ(list.calibrations_size(), 3);
    EXPECT_EQ(list.calibrations(0).id(), "lab-1");
    EXPECT_TRUE(list.calibrations(0).has_irf_gains());
    EXPECT_EQ(list.calibrations(2).id(), "lab-2");
  }
  {
    grpc::ClientContext context;
    AddToken(&context);
    v1::DeleteCalibrationRequest request;
    request.set_id("lab-1");
    v1::DeleteCalibrationResponse response;
    ASSERT_TRUE(
        calibration_->DeleteCalibration(&context, request, &response).ok());
    EXPECT_EQ(response.deleted(), 2u);
  }
  {
    grpc::ClientContext context;
    v1::GetCalibrationRequest request;
    request.set_id("lab-1");
    v1::Calibration got;
    EXPECT_EQ(
        calibration_->GetCalibration(&context, request, &got).error_code(),
        grpc::StatusCode::NOT_FOUND);
  }
  EXPECT_EQ(server_->metrics().calibrations().Value(), 1);
  // The store survives a restart.
  Restart(TestOptions(dir_));
  grpc::ClientContext context;
  v1::ListCalibrationsRequest request;
  v1::ListCalibrationsResponse list;
  ASSERT_TRUE(calibration_->ListCalibrations(&context, request, &list).ok());
  ASSERT_EQ(list.calibrations_size(), 1);
  EXPECT_EQ(list.calibrations(0).id(), "lab-2");
  EXPECT_EQ(server_->metrics().calibrations().Value(), 1);
}

TEST_F(CalibrationServiceTest, InvalidCalibrationsAreRejectedNamingTheField) {
  v1::Calibration c = IrfCalibration("../../etc", GainA);
  v1::Calibration out;
  grpc::Status s = Put(c, &out);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("calibration.id"), std::string::npos);
  c = IrfCalibration("ok", GainA);
  c.mutable_irf_gains()->mutable_data()->resize(17);
  s = Put(c, &out);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("calibration.irf_gains"), std::string::npos)
      << s.error_message();
  // Compensation matrices that would give every pixel NaN, 0 or Inf.
  const struct {
    PhasorMatrix matrix;
    const char* message;
  } unusable[] = {
      {PhasorMatrix::Zero(16, 16), "compensation matrix is zero"},
      {1e300 * PhasorMatrix::Identity(16, 16),
       "compensation matrix has a gain"},
      {PhasorMatrix::Ones(16, 16), "compensation matrix is singular"},
  };
  for (const auto& u : unusable) {
    c = IrfCalibration("ok", GainA);
    wire::PackPhasorMatrix(u.matrix, c.mutable_compensation());
    s = Put(c, &out);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << u.message;
    EXPECT_NE(s.error_message().find(std::string("compensation: ") + u.message),
              std::string::npos)
        << s.error_message();
  }
  grpc::ClientContext context;
  v1::GetCalibrationRequest get;
  get.set_id("a/b");
  EXPECT_EQ(calibration_->GetCalibration(&context, get, &out).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(CalibrationServiceTest, RequestsThatDoNotParseGetInvalidArgument) {
  const struct {
    const char* method;
    const char* type;
  } methods[] = {
      {"PutCalibration", "PutCalibrationRequest"},
      {"GetCalibration", "GetCalibrationRequest"},
      {"ListCalibrations", "ListCalibrationsRequest"},
      {"DeleteCalibration", "DeleteCalibrationRequest"},
      {"BuildFromSweep", "BuildFromSweepRequest"},
  };
  for (const auto& m : methods) {
    const grpc::Status s =
        RawUnaryRpc(channel_,
                    std::string("/tof.v1.CalibrationService/") + m.method,
                    kUnparseableMessage);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << m.method;
    EXPECT_EQ(s.error_message(),
              std::string("request: 4 bytes that do not parse as a tof.v1.") +
                  m.type);
  }
  EXPECT_EQ(server_->store().version_count(), 0u);
}

// Credentials are checked before the request is parsed: a caller without
// the token learns nothing about what it sent.
TEST_F(CalibrationServiceTest,
       UnauthorisedWritesAreRefusedBeforeTheyAreParsed) {
  for (const char* method :
       {"PutCalibration", "DeleteCalibration", "BuildFromSweep"}) {
    const grpc::Status s =
        RawUnaryRpc(channel_,
                    std::string("/tof.v1.CalibrationService/") + method,
                    kUnparseableMessage,
                    /*with_token=*/false);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAUTHENTICATED) << method;
  }
}

TEST_F(CalibrationServiceTest, WritesNeedTheBearerToken) {
  v1::Calibration out;
  const v1::Calibration c = IrfCalibration("cam", GainA);
  EXPECT_EQ(Put(c, &out, nullptr).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(Put(c, &out, "wrong").error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  {
    grpc::ClientContext context;
    context.AddMetadata("authorization", std::string("Basic ") + kTestToken);
    v1::PutCalibrationRequest request;
    *request.mutable_calibration() = c;
    EXPECT_EQ(
        calibration_->PutCalibration(&context, request, &out).error_code(),
        grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext context;
    v1::DeleteCalibrationRequest request;
    request.set_id("cam");
    v1::DeleteCalibrationResponse response;
    EXPECT_EQ(calibration_->DeleteCalibration(&context, request, &response)
                  .error_code(),
              grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    grpc::ClientContext context;
    AddToken(&context, "nope");
    v1::BuildFromSweepRequest request;
    v1::Calibration built;
    EXPECT_EQ(
        calibration_->BuildFromSweep(&context, request, &built).error_code(),
        grpc::StatusCode::PERMISSION_DENIED);
  }
  EXPECT_EQ(server_->store().version_count(), 0u);
  ASSERT_TRUE(Put(c, &out).ok());
  // Reads need no token.
  grpc::ClientContext context;
  v1::ListCalibrationsResponse list;
  EXPECT_TRUE(calibration_->ListCalibrations(&context, {}, &list).ok());
  EXPECT_EQ(list.calibrations_size(), 1);
}

TEST_F(CalibrationServiceTest, NoTokenConfiguredRefusesWritesUnlessAllowed) {
  server::ServerOptions o = TestOptions(dir_);
  o.token.clear();
  Restart(o);
  v1::Calibration out;
  const v1::Calibration c = IrfCalibration("cam", GainA);
  grpc::Status s = Put(c, &out, nullptr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(s.error_message().find("--allow-unauthenticated-writes"),
            std::string::npos);
  EXPECT_EQ(Put(c, &out).error_code(), grpc::StatusCode::PERMISSION_DENIED);
  o.allow_unauthenticated_writes = true;
  Restart(o);
  EXPECT_TRUE(Put(c, &out, nullptr).ok());
}

TEST_F(CalibrationServiceTest, BuildFromSweepComputesAndStoresTheCompensation) {
  // A sweep whose measured response is the ideal one distorted by a fixed
  // linear mixing M: eq. 19 must recover C = M^-1 on the plan.
  const FrequencyPlan plan = FrequencyPlan::Default();
  const int n = plan.size();
  const int eta = 64;
  std::vector<double> delays(eta);
  for (int k = 0; k < eta; ++k) {
    delays[k] = DepthToDelay(37.0 * k / eta);
  }
  const PhasorMatrix ideal = IdealSensingMatrix(plan, delays);
  PhasorMatrix mixing = PhasorMatrix::Identity(n, n);
  for (int i = 0; i + 1 < n; ++i) mixing(i, i + 1) = Complex(0.05, -0.02);
  const PhasorMatrix measured = mixing * ideal;

  v1::BuildFromSweepRequest request;
  request.set_id("swept");
  request.set_sensor_id("cam-9");
  request.set_kind(v1::COMPENSATION_KIND_BOTH);
  (void)wire::PackFloat64(
      delays, {static_cast<std::uint64_t>(eta)}, request.mutable_delays_s());
  wire::PackPhasorMatrix(measured, request.mutable_measured());
  std::vector<double> pdf(eta, 1.0);
  (void)wire::PackFloat64(
      pdf, {static_cast<std::uint64_t>(eta)}, request.mutable_depth_pdf());
  (*request.mutable_metadata())["rig"] = "bench-2";
  grpc::ClientContext context;
  AddToken(&context);
  v1::Calibration built;
  const grpc::Status s =
      calibration_->BuildFromSweep(&context, request, &built);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(built.id(), "swept");
  EXPECT_EQ(built.version(), 1u);
  EXPECT_EQ(built.sensor_id(), "cam-9");
  EXPECT_EQ(built.metadata().at("rig"), "bench-2");
  StatusOr<CalibrationData> data = wire::CalibrationFromProto(built);
  ASSERT_TRUE(data.ok()) << data.status().ToString();
  const PhasorMatrix inverse = mixing.inverse();
  EXPECT_LT((data->compensation - inverse).norm(), 1e-9 * inverse.norm());
  EXPECT_LT((data->pdf_compensation - inverse).norm(), 1e-9 * inverse.norm());
  ASSERT_EQ(data->depth_pdf_m.size(), static_cast<std::size_t>(eta));
  EXPECT_NEAR(data->depth_pdf_m[eta / 2], 37.0 * (eta / 2) / eta, 1e-9);
  // Stored: a stream can use it right away.
  v1::Calibration got;
  grpc::ClientContext get_context;
  v1::GetCalibrationRequest get;
  get.set_id("swept");
  ASSERT_TRUE(calibration_->GetCalibration(&get_context, get, &got).ok());
  EXPECT_EQ(got.version(), 1u);

  // Errors name the request field.
  const struct {
    std::function<void(v1::BuildFromSweepRequest*)> mutate;
    const char* message;
  } cases[] = {
      {[](auto* r) { r->set_id("bad id"); }, "id: "},
      {[](auto* r) { r->set_kind(v1::COMPENSATION_KIND_UNSPECIFIED); },
       "kind: "},
      {[](auto* r) { r->mutable_measured()->mutable_data()->resize(10); },
       "measured: "},
      {[](auto* r) { r->clear_depth_pdf(); }, "depth_pdf: absent; kinds"},
      {[n](auto* r) {
         (void)wire::PackFloat64(std::vector<double>(n - 1, 0.0),
                                 {static_cast<std::uint64_t>(n - 1)},
                                 r->mutable_delays_s());
       },
       "delays_s: 15 sweep delays"},
      {[eta](auto* r) {
         (void)wire::PackFloat64(std::vector<double>(eta, 0.0),
                                 {static_cast<std::uint64_t>(eta)},
                                 r->mutable_delays_s());
       },
       "measured: eq. 19: self-compensation: Phi_I Phi_I^* is singular"},
  };
  for (const auto& c : cases) {
    v1::BuildFromSweepRequest bad = request;
    c.mutate(&bad);
    grpc::ClientContext bad_context;
    AddToken(&bad_context);
    const grpc::Status e =
        calibration_->BuildFromSweep(&bad_context, bad, &built);
    EXPECT_EQ(e.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.message;
    EXPECT_EQ(e.error_message().rfind(c.message, 0), 0u) << e.error_message();
  }
  EXPECT_EQ(server_->store().version_count(), 1u);
}

TEST_F(CalibrationServiceTest, StreamsKeepTheirCalibrationSnapshot) {
  constexpr int rows = 8, cols = 8;
  v1::Calibration stored;
  ASSERT_TRUE(Put(IrfCalibration("cam", GainA), &stored).ok());
  v1::StreamConfig config = MakeConfig(rows, cols, v1::METHOD_MATRIX_PENCIL, 2);
  config.set_calibration_id("cam");
  config.add_refinements(v1::REFINEMENT_IRF);

  grpc::ClientContext context;
  std::unique_ptr<Stream> stream = reconstruction_->Reconstruct(&context);
  ASSERT_TRUE(stream->Write(ConfigRequest(config)));
  auto check = [&](std::uint64_t id) {
    ASSERT_TRUE(
        stream->Write(FrameRequest(MakeFrame(id, rows, cols, true, GainA))));
    v1::DepthResult r;
    ASSERT_TRUE(stream->Read(&r));
    ASSERT_EQ(r.status_code(), 0) << r.error_message();
    EXPECT_EQ(r.calibration_id(), "cam");
    EXPECT_EQ(r.calibration_version(), 1u);
    ASSERT_EQ(r.refinements_size(), 1);
    EXPECT_EQ(r.refinements(0), v1::REFINEMENT_IRF);
    StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(r);
    ASSERT_TRUE(maps.ok());
    EXPECT_NEAR(maps->depth(0, 1, 1), NearDepth(id, 1, 1), 1e-3);
    EXPECT_NEAR(maps->depth(1, 1, 1), kFarDepthM, 1e-3);
  };
  check(0);
  // A new version with a different response is written while streaming.
  ASSERT_TRUE(Put(IrfCalibration("cam", GainB), &stored).ok());
  EXPECT_EQ(stored.version(), 2u);
  check(1);
  check(2);
  stream->WritesDone();
  v1::DepthResult r;
  EXPECT_FALSE(stream->Read(&r));
  EXPECT_TRUE(stream->Finish().ok());

  // A new stream picks up v2 (and, on frames made with gain A, now gets
  // wrong depths - proving the snapshot above mattered).
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = config;
  *request.mutable_frame() = MakeFrame(3, rows, cols, true, GainA);
  grpc::ClientContext unary;
  ASSERT_TRUE(reconstruction_->ReconstructFrame(&unary, request, &r).ok());
  EXPECT_EQ(r.calibration_version(), 2u);
  StatusOr<DepthMaps> maps = wire::DepthMapsFromProto(r);
  ASSERT_TRUE(maps.ok());
  EXPECT_GT(std::abs(maps->depth(0, 1, 1) - NearDepth(3, 1, 1)), 0.01);
  // A pinned version still works.
  request.mutable_config()->set_calibration_version(1);
  grpc::ClientContext pinned;
  ASSERT_TRUE(reconstruction_->ReconstructFrame(&pinned, request, &r).ok());
  EXPECT_EQ(r.calibration_version(), 1u);
}

TEST_F(CalibrationServiceTest,
       RefinementWithoutTheDataItNeedsIsAPreconditionError) {
  v1::Calibration stored;
  ASSERT_TRUE(Put(IrfCalibration("cam", GainA), &stored).ok());
  v1::StreamConfig config = MakeConfig(8, 8);
  config.set_calibration_id("cam");
  config.add_refinements(v1::REFINEMENT_SC);  // the calibration has no C
  v1::ReconstructFrameRequest request;
  *request.mutable_config() = config;
  *request.mutable_frame() = MakeFrame(0, 8, 8);
  grpc::ClientContext context;
  v1::DepthResult r;
  const grpc::Status s =
      reconstruction_->ReconstructFrame(&context, request, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(s.error_message().find("compensation"), std::string::npos)
      << s.error_message();
}

}  // namespace
}  // namespace tof::testing
