#pragma once
// The services' methods are registered raw (their messages as gRPC byte
// buffers) and parse requests here. With typed methods gRPC 1.51 ends a
// stream whose message does not parse as if the client had closed it
// (status OK, the frames after it unanswered) and fails a unary call with
// UNIMPLEMENTED and no message; raw, such a request gets INVALID_ARGUMENT
// naming what it should have been.

#include <google/protobuf/message.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/proto_utils.h>

#include <string>
#include <string_view>

#include "tof/cancellation.h"
#include "tof/server/metrics.h"

namespace tof::server {

// Parses `bytes` (consumed) into *message as a tof.v1.<type_name>. Returns
// "" on success, else the error to report ("request: 4 bytes that do not
// parse as a tof.v1.ReconstructRequest"), with *message cleared.
std::string ParseRequest(grpc::ByteBuffer* bytes,
                         std::string_view type_name,
                         google::protobuf::Message* message);

grpc::Status SerializeResponse(const google::protobuf::Message& message,
                               grpc::ByteBuffer* bytes);

// One raw unary call with a typed request and response. Start parses the
// request; the method then works on request() / response() (on any thread)
// and ends the call with Finish, which serialises the response when the
// status is OK, counts an error in tof_rpc_errors_total{method, code},
// finishes the reactor and frees the call. Returns the reactor for the
// method to return. cancellation() is cancelled when the client cancels the
// call or its deadline passes, for long work to poll (valid until Finish).
template <class Request, class Response>
class RawUnaryCall final {
 public:
  // Finishes the call with `admission` when that is not OK (e.g. the
  // caller's credentials do not authorise it: then the request is not even
  // parsed), else with INVALID_ARGUMENT when the request does not parse;
  // then *reactor is set and nullptr returned.
  static RawUnaryCall* Start(const grpc::ByteBuffer* request_bytes,
                             grpc::ByteBuffer* response_bytes,
                             std::string_view method,
                             Metrics* metrics,
                             grpc::ServerUnaryReactor** reactor,
                             const grpc::Status& admission = grpc::Status::OK) {
    auto* call = new RawUnaryCall(response_bytes, method, metrics);
    if (!admission.ok()) {
      *reactor = call->Finish(admission);
      return nullptr;
    }
    grpc::ByteBuffer bytes(*request_bytes);  // shares the slices
    const std::string error =
        ParseRequest(&bytes, Request::descriptor()->name(), &call->request_);
    if (!error.empty()) {
      *reactor =
          call->Finish(grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, error));
      return nullptr;
    }
    *reactor = call->reactor_;
    return call;
  }

  const Request& request() const { return request_; }
  Response* response() { return &response_; }
  const Cancellation* cancellation() const { return &reactor_->cancellation(); }

  grpc::ServerUnaryReactor* Finish(grpc::Status status) {
    Reactor* reactor = reactor_;
    if (status.ok()) {
      grpc::Status serialized = SerializeResponse(response_, response_bytes_);
      if (!serialized.ok()) {
        status = grpc::Status(grpc::StatusCode::INTERNAL,
                              "response: " + serialized.error_message());
      }
    }
    if (!status.ok()) {
      metrics_->CountRpcError(method_, GrpcCodeName(status.error_code()));
    }
    delete this;
    reactor->Finish(std::move(status));
    return reactor;
  }

 private:
  // Records the call's cancellation; gRPC's last callback deletes it (after
  // Finish).
  class Reactor final : public grpc::ServerUnaryReactor {
   public:
    const Cancellation& cancellation() const { return cancellation_; }
    void OnCancel() override { cancellation_.Cancel(); }
    void OnDone() override { delete this; }

   private:
    Cancellation cancellation_;
  };

  RawUnaryCall(grpc::ByteBuffer* response_bytes,
               std::string_view method,
               Metrics* metrics)
      : reactor_(new Reactor),
        response_bytes_(response_bytes),
        method_(method),
        metrics_(metrics) {}

  Reactor* const reactor_;
  grpc::ByteBuffer* const response_bytes_;
  const std::string_view method_;
  Metrics* const metrics_;
  Request request_;
  Response response_;
};

}  // namespace tof::server
