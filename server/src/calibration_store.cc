#include "tof/server/calibration_store.h"

#include <chrono>

#include "tof/server/grpc_status.h"
#include "tof/wire/array_codec.h"
#include "tof/wire/calibration_codec.h"

namespace tof::server {

grpc::Status CheckCalibrationId(const std::string& id, const char* field) {
  Status s = wire::ValidateCalibrationId(id, field);
  return s.ok() ? grpc::Status::OK
                : grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, s.message());
}

std::int64_t NowUnixNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

v1::CalibrationSummary SummarizeCalibration(const v1::Calibration& c) {
  v1::CalibrationSummary s;
  s.set_id(c.id());
  s.set_version(c.version());
  s.set_sensor_id(c.sensor_id());
  s.set_create_time_ns(c.create_time_ns());
  s.set_has_irf_gains(!wire::IsAbsent(c.irf_gains()));
  s.set_has_compensation(!wire::IsAbsent(c.compensation()));
  s.set_has_pdf_compensation(!wire::IsAbsent(c.pdf_compensation()));
  return s;
}

grpc::Status DecodeStoredCalibration(const std::string& bytes,
                                     const std::string& id,
                                     std::uint32_t version,
                                     CalibrationStore::Entry* out) {
  auto proto = std::make_shared<v1::Calibration>();
  if (!proto->ParseFromString(bytes)) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        "corrupt (not a tof.v1.Calibration)");
  }
  if (proto->id() != id || proto->version() != version) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        "holds id \"" + proto->id() + "\" version " +
                            std::to_string(proto->version()) + ", not \"" + id +
                            "\" version " + std::to_string(version));
  }
  StatusOr<CalibrationData> data = wire::CalibrationFromProto(*proto);
  if (!data.ok()) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS,
                        "invalid: " + data.status().message());
  }
  out->proto = std::move(proto);
  out->data = std::make_shared<const CalibrationData>(std::move(data).value());
  return grpc::Status::OK;
}

grpc::Status CalibrationStore::Put(v1::Calibration calibration, Entry* out) {
  grpc::Status id_ok = CheckCalibrationId(calibration.id(), "calibration.id");
  if (!id_ok.ok()) return id_ok;
  StatusOr<CalibrationData> data = wire::CalibrationFromProto(calibration);
  if (!data.ok()) return ToGrpcStatus(data.status());
  grpc::Status stored = Insert(&calibration, &data.value());
  if (!stored.ok()) return stored;
  Entry entry{std::make_shared<const v1::Calibration>(std::move(calibration)),
              std::make_shared<const CalibrationData>(std::move(data).value())};
  SnapshotPut(entry);
  NotifyObserver();
  if (out) *out = std::move(entry);
  return grpc::Status::OK;
}

grpc::Status CalibrationStore::FindInSnapshot(const std::string& id,
                                              std::uint32_t version,
                                              Entry* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end() || it->second.empty()) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND,
                        "calibration \"" + id + "\" not found");
  }
  if (version == 0) {
    *out = it->second.rbegin()->second;
    return grpc::Status::OK;
  }
  auto v = it->second.find(version);
  if (v == it->second.end()) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND,
                        "calibration \"" + id + "\" has no version " +
                            std::to_string(version) + " (latest is " +
                            std::to_string(it->second.rbegin()->first) + ")");
  }
  *out = v->second;
  return grpc::Status::OK;
}

grpc::Status CalibrationStore::Get(const std::string& id,
                                   std::uint32_t version,
                                   Entry* out) const {
  grpc::Status id_ok = CheckCalibrationId(id, "id");
  if (!id_ok.ok()) return id_ok;
  grpc::Status found = FindInSnapshot(id, version, out);
  if (found.error_code() != grpc::StatusCode::NOT_FOUND) return found;
  RefreshOnMiss(id);
  return FindInSnapshot(id, version, out);
}

grpc::Status CalibrationStore::List(
    const std::string& id, std::vector<v1::CalibrationSummary>* out) const {
  if (!id.empty()) {
    grpc::Status id_ok = CheckCalibrationId(id, "id");
    if (!id_ok.ok()) return id_ok;
    RefreshOnMiss(id);
  }
  out->clear();
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [key, versions] : entries_) {
    if (!id.empty() && key != id) continue;
    for (const auto& [version, entry] : versions) {
      out->push_back(SummarizeCalibration(*entry.proto));
    }
  }
  return grpc::Status::OK;
}

grpc::Status CalibrationStore::Delete(const std::string& id,
                                      std::uint32_t version,
                                      std::uint32_t* deleted) {
  grpc::Status id_ok = CheckCalibrationId(id, "id");
  if (!id_ok.ok()) return id_ok;
  RefreshOnMiss(id);
  std::vector<std::uint32_t> victims;
  for (std::uint32_t v : SnapshotVersions(id)) {
    if (version == 0 || v == version) victims.push_back(v);
  }
  if (deleted) *deleted = 0;
  if (victims.empty()) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND,
                        version == 0
                            ? "calibration \"" + id + "\" not found"
                            : "calibration \"" + id + "\" has no version " +
                                  std::to_string(version));
  }
  std::uint32_t count = 0;
  grpc::Status removed = Remove(id, victims, &count);
  if (removed.ok()) {
    for (std::uint32_t v : victims) SnapshotErase(id, v);
  } else {
    RefreshOnMiss(id);  // a backend that removed part of them says which
  }
  NotifyObserver();
  if (deleted) *deleted = count;
  return removed;
}

std::size_t CalibrationStore::version_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::size_t n = 0;
  for (const auto& [id, versions] : entries_) n += versions.size();
  return n;
}

void CalibrationStore::SetObserver(std::function<void()> observer) {
  std::lock_guard<std::mutex> lock(mu_);
  observer_ = std::move(observer);
}

void CalibrationStore::NotifyObserver() const {
  std::function<void()> observer;
  {
    std::lock_guard<std::mutex> lock(mu_);
    observer = observer_;
  }
  if (observer) observer();
}

void CalibrationStore::SnapshotPut(Entry entry) const {
  std::lock_guard<std::mutex> lock(mu_);
  const std::string& id = entry.proto->id();
  const std::uint32_t version = entry.proto->version();
  entries_[id][version] = std::move(entry);
}

void CalibrationStore::SnapshotErase(const std::string& id,
                                     std::uint32_t version) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  it->second.erase(version);
  if (it->second.empty()) entries_.erase(it);
}

namespace {

bool SameVersions(const std::map<std::uint32_t, CalibrationStore::Entry>& a,
                  const std::map<std::uint32_t, CalibrationStore::Entry>& b) {
  if (a.size() != b.size()) return false;
  for (auto i = a.begin(), j = b.begin(); i != a.end(); ++i, ++j) {
    if (i->first != j->first) return false;
  }
  return true;
}

}  // namespace

bool CalibrationStore::SnapshotReplace(const std::string& id,
                                       Versions versions) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  const bool changed = it == entries_.end()
                           ? !versions.empty()
                           : !SameVersions(it->second, versions);
  if (versions.empty()) {
    if (it != entries_.end()) entries_.erase(it);
  } else {
    entries_[id] = std::move(versions);
  }
  return changed;
}

bool CalibrationStore::SnapshotReplaceAll(
    std::map<std::string, Versions> all) const {
  std::lock_guard<std::mutex> lock(mu_);
  bool changed = all.size() != entries_.size();
  for (auto i = all.begin(), j = entries_.begin(); !changed && i != all.end();
       ++i, ++j) {
    changed = i->first != j->first || !SameVersions(i->second, j->second);
  }
  entries_ = std::move(all);
  return changed;
}

bool CalibrationStore::SnapshotFind(const std::string& id,
                                    std::uint32_t version,
                                    Entry* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = entries_.find(id);
  if (it == entries_.end()) return false;
  auto v = it->second.find(version);
  if (v == it->second.end()) return false;
  if (out) *out = v->second;
  return true;
}

std::vector<std::uint32_t> CalibrationStore::SnapshotVersions(
    const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::uint32_t> out;
  auto it = entries_.find(id);
  if (it == entries_.end()) return out;
  for (const auto& [v, entry] : it->second) out.push_back(v);
  return out;
}

}  // namespace tof::server
