// TLS and mutual TLS: certificates are generated in the test with the
// openssl command-line tool (a throw-away CA, a server certificate for
// localhost / 127.0.0.1 and a client certificate).

#include <grpcpp/grpcpp.h>
#include <grpcpp/security/credentials.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "service/server_fixture.h"

namespace tof::testing {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs a shell command; true on exit status 0.
bool RunShell(const std::string& command) {
  return std::system((command + " >/dev/null 2>&1").c_str()) == 0;
}

class TlsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    certs_ = new TempDir();
    const std::string d = certs_->path();
    const std::string ec =
        "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    ok_ =
        RunShell("cd " + d + " && openssl req -x509 " + ec +
                 " -keyout ca.key -out ca.pem -days 2 -subj /CN=tof-test-ca") &&
        RunShell("cd " + d + " && openssl req " + ec +
                 " -keyout server.key -out server.csr -subj /CN=localhost") &&
        RunShell("cd " + d +
                 " && printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\\n"
                 "extendedKeyUsage=serverAuth\\n' > server.ext") &&
        RunShell(
            "cd " + d +
            " && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key "
            "-CAcreateserial -out server.pem -days 2 -extfile server.ext") &&
        RunShell(
            "cd " + d + " && openssl req " + ec +
            " -keyout client.key -out client.csr -subj /CN=tof-test-client") &&
        RunShell("cd " + d +
                 " && printf 'extendedKeyUsage=clientAuth\\n' > client.ext") &&
        RunShell(
            "cd " + d +
            " && openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key "
            "-CAcreateserial -out client.pem -days 2 -extfile client.ext");
  }
  static void TearDownTestSuite() {
    delete certs_;
    certs_ = nullptr;
  }

  void SetUp() override {
    ASSERT_TRUE(ok_) << "openssl failed to make certificates";
  }

  static std::string Cert(const char* name) { return certs_->Sub(name); }

  std::shared_ptr<grpc::Channel> TlsChannel(int port, bool with_client_cert) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = ReadFile(Cert("ca.pem"));
    if (with_client_cert) {
      ssl.pem_private_key = ReadFile(Cert("client.key"));
      ssl.pem_cert_chain = ReadFile(Cert("client.pem"));
    }
    grpc::ChannelArguments args;
    args.SetSslTargetNameOverride("localhost");
    return grpc::CreateCustomChannel(
        "127.0.0.1:" + std::to_string(port), grpc::SslCredentials(ssl), args);
  }

  // ListCalibrations with a 5 s deadline.
  static grpc::Status Call(const std::shared_ptr<grpc::Channel>& channel) {
    auto stub = v1::CalibrationService::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::seconds(5));
    v1::ListCalibrationsResponse response;
    return stub->ListCalibrations(&context, {}, &response);
  }

  static TempDir* certs_;
  static bool ok_;
  TempDir dir_;
};

TempDir* TlsTest::certs_ = nullptr;
bool TlsTest::ok_ = false;

TEST_F(TlsTest, ServerTlsAcceptsTlsClientsOnly) {
  server::ServerOptions o = TestOptions(dir_);
  o.tls_cert = Cert("server.pem");
  o.tls_key = Cert("server.key");
  auto server = StartServer(o);
  ASSERT_NE(server, nullptr);
  EXPECT_TRUE(server->tls());
  const grpc::Status secure = Call(TlsChannel(server->port(), false));
  EXPECT_TRUE(secure.ok()) << secure.error_message();
  EXPECT_FALSE(Call(Connect(server->port())).ok());  // plaintext client

  // Calibration writes over TLS still need the token.
  auto stub =
      v1::CalibrationService::NewStub(TlsChannel(server->port(), false));
  grpc::ClientContext context;
  v1::PutCalibrationRequest request;
  request.mutable_calibration()->set_id("x");
  v1::Calibration out;
  EXPECT_EQ(stub->PutCalibration(&context, request, &out).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  grpc::ClientContext authorized;
  AddToken(&authorized);
  EXPECT_TRUE(stub->PutCalibration(&authorized, request, &out).ok());
}

TEST_F(TlsTest, MutualTlsRequiresAClientCertificate) {
  server::ServerOptions o = TestOptions(dir_);
  o.tls_cert = Cert("server.pem");
  o.tls_key = Cert("server.key");
  o.tls_client_ca = Cert("ca.pem");
  auto server = StartServer(o);
  ASSERT_NE(server, nullptr);
  const grpc::Status with_cert = Call(TlsChannel(server->port(), true));
  EXPECT_TRUE(with_cert.ok()) << with_cert.error_message();
  EXPECT_FALSE(Call(TlsChannel(server->port(), false)).ok());
  EXPECT_FALSE(Call(Connect(server->port())).ok());
}

TEST_F(TlsTest, BadTlsOptionsAreRejectedAtStart) {
  server::ServerOptions o = TestOptions(dir_);
  o.tls_cert = Cert("server.pem");  // no key
  std::unique_ptr<server::TofServer> server;
  Status s = server::TofServer::Start(o, &server);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("--tls-key"), std::string::npos) << s.message();
  o.tls_key = Cert("missing.key");
  s = server::TofServer::Start(o, &server);
  EXPECT_NE(s.message().find("--tls-key"), std::string::npos) << s.message();
  o = TestOptions(dir_);
  o.tls_client_ca = Cert("ca.pem");
  s = server::TofServer::Start(o, &server);
  EXPECT_NE(s.message().find("--tls-client-ca"), std::string::npos)
      << s.message();
}

}  // namespace
}  // namespace tof::testing
