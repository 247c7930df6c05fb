#pragma once
// Conversions between the tof.v1 enums and their core counterparts.
// *FromProto reject UNSPECIFIED and unknown values (proto3 enums are open)
// with INVALID_ARGUMENT naming `field`.

#include <optional>
#include <string>
#include <string_view>

#include "tof/estimator.h"
#include "tof/pipeline.h"
#include "tof/raw_frame.h"
#include "tof/status.h"
#include "tof/v1/reconstruction.pb.h"
#include "tof/v1/sensor.pb.h"

namespace tof::wire {

StatusOr<Method> MethodFromProto(v1::Method method, std::string_view field);
v1::Method MethodToProto(Method method);

StatusOr<Refinement> RefinementFromProto(v1::Refinement refinement,
                                         std::string_view field);
v1::Refinement RefinementToProto(Refinement refinement);

StatusOr<SampleLayout> SampleLayoutFromProto(v1::SampleLayout layout,
                                             std::string_view field);
v1::SampleLayout SampleLayoutToProto(SampleLayout layout);

// The canonical name of a gRPC status code (google.rpc.Code): "OK",
// "INVALID_ARGUMENT", ... "UNAUTHENTICATED"; nullopt outside 0..16, so each
// caller picks its own spelling for codes it does not know.
std::optional<std::string_view> GrpcCodeName(int code);

}  // namespace tof::wire
