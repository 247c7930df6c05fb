#include "tof/wire/depth_result_codec.h"

#include <string>

#include "tof/wire/array_codec.h"

namespace tof::wire {

Status DepthMapsToProto(const DepthMaps& maps, v1::DepthResult* out) {
  if (maps.rows < 0 || maps.cols < 0 || maps.max_paths < 0) {
    return InvalidArgument("depth maps: negative rows, cols or max_paths");
  }
  const auto p = static_cast<std::uint64_t>(maps.max_paths);
  const auto r = static_cast<std::uint64_t>(maps.rows);
  const auto c = static_cast<std::uint64_t>(maps.cols);
  v1::DepthResult tmp;
  Status s = PackFloat32(maps.depth_m, {p, r, c}, tmp.mutable_depth_m());
  if (!s.ok()) return InvalidArgument("depth maps depth_m: " + s.message());
  s = PackFloat32(maps.amplitude, {p, r, c}, tmp.mutable_amplitude());
  if (!s.ok()) return InvalidArgument("depth maps amplitude: " + s.message());
  s = PackUint8(maps.path_count, {r, c}, tmp.mutable_path_count());
  if (!s.ok()) return InvalidArgument("depth maps path_count: " + s.message());
  s = PackFloat32(maps.residual, {r, c}, tmp.mutable_quality());
  if (!s.ok()) return InvalidArgument("depth maps residual: " + s.message());
  out->mutable_depth_m()->Swap(tmp.mutable_depth_m());
  out->mutable_amplitude()->Swap(tmp.mutable_amplitude());
  out->mutable_path_count()->Swap(tmp.mutable_path_count());
  out->mutable_quality()->Swap(tmp.mutable_quality());
  return Status::Ok();
}

StatusOr<DepthMaps> DepthMapsFromProto(const v1::DepthResult& result,
                                       std::string_view field) {
  const std::string f(field);
  StatusOr<TypedArray<float>> depth =
      UnpackFloat32(result.depth_m(), f + ".depth_m", 3);
  if (!depth.ok()) return depth.status();
  StatusOr<TypedArray<float>> amplitude =
      UnpackFloat32(result.amplitude(), f + ".amplitude", 3);
  if (!amplitude.ok()) return amplitude.status();
  TOF_RETURN_IF_ERROR(
      CheckShape(amplitude->shape, depth->shape, f + ".amplitude"));
  const Shape plane = {depth->shape[1], depth->shape[2]};
  StatusOr<TypedArray<std::uint8_t>> count =
      UnpackUint8(result.path_count(), f + ".path_count", 2);
  if (!count.ok()) return count.status();
  TOF_RETURN_IF_ERROR(CheckShape(count->shape, plane, f + ".path_count"));
  StatusOr<TypedArray<float>> quality =
      UnpackFloat32(result.quality(), f + ".quality", 2);
  if (!quality.ok()) return quality.status();
  TOF_RETURN_IF_ERROR(CheckShape(quality->shape, plane, f + ".quality"));

  DepthMaps maps;
  maps.max_paths = static_cast<int>(depth->shape[0]);
  maps.rows = static_cast<int>(depth->shape[1]);
  maps.cols = static_cast<int>(depth->shape[2]);
  maps.depth_m = std::move(depth->values);
  maps.amplitude = std::move(amplitude->values);
  maps.path_count = std::move(count->values);
  maps.residual = std::move(quality->values);
  return maps;
}

void StageTimingsToProto(const StageTimings& stages,
                         double queue_wait_seconds,
                         double total_seconds,
                         v1::StageTimings* out) {
  out->set_queue_wait_seconds(queue_wait_seconds);
  out->set_decode_seconds(stages.decode_s);
  out->set_refine_seconds(stages.refine_s);
  out->set_estimate_seconds(stages.estimate_s);
  out->set_total_seconds(total_seconds);
}

}  // namespace tof::wire
