// The bearer-token check of calibration writes (auth.h) against every near
// miss of the right header: an empty token, a prefix or extension of the
// token, another scheme or spelling of "Bearer".

#include "tof/server/auth.h"

#include <gtest/gtest.h>

namespace tof::server {
namespace {

constexpr char kToken[] = "s3cret-token";

grpc::StatusCode Check(const WriteAuthorizer& auth, const char* header) {
  const std::string value = header;
  return auth.CheckHeader(&value).error_code();
}

TEST(WriteAuthorizer, OnlyTheExactBearerTokenPasses) {
  const WriteAuthorizer auth(kToken, /*allow_unauthenticated_writes=*/false);
  EXPECT_EQ(Check(auth, "Bearer s3cret-token"), grpc::StatusCode::OK);
  for (const char* wrong : {"Bearer ",
                            "Bearer s3cret-toke",
                            "Bearer s3cret-token!",
                            "Bearer s3cret-token ",
                            "Bearer  s3cret-token",
                            "Bearer S3CRET-TOKEN",
                            "Bearer x3cret-token"}) {
    EXPECT_EQ(Check(auth, wrong), grpc::StatusCode::PERMISSION_DENIED)
        << "'" << wrong << "'";
  }
  for (const char* malformed : {"",
                                "Bearer",
                                "bearer s3cret-token",
                                "Basic s3cret-token",
                                "s3cret-token",
                                " Bearer s3cret-token"}) {
    EXPECT_EQ(Check(auth, malformed), grpc::StatusCode::UNAUTHENTICATED)
        << "'" << malformed << "'";
  }
  EXPECT_EQ(auth.CheckHeader(nullptr).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

TEST(WriteAuthorizer, NoTokenRefusesEveryWriteUnlessAllowed) {
  const WriteAuthorizer closed("", false);
  EXPECT_EQ(Check(closed, "Bearer "), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(Check(closed, "Bearer anything"),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(closed.CheckHeader(nullptr).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  const WriteAuthorizer open("", true);
  EXPECT_EQ(open.CheckHeader(nullptr).error_code(), grpc::StatusCode::OK);
  // A configured token is never bypassed by the flag.
  const WriteAuthorizer both(kToken, true);
  EXPECT_EQ(both.CheckHeader(nullptr).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(Check(both, "Bearer "), grpc::StatusCode::PERMISSION_DENIED);
}

}  // namespace
}  // namespace tof::server
