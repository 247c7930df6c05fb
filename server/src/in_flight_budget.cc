#include "tof/server/in_flight_budget.h"

#include <cassert>

namespace tof::server {

InFlightBudget::InFlightBudget(std::uint64_t budget_bytes, Metrics* metrics)
    : budget_bytes_(budget_bytes), metrics_(metrics) {
  std::lock_guard<std::mutex> lock(mu_);
  PublishLocked();
}

std::uint64_t InFlightBudget::taken_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return taken_;
}

std::uint64_t InFlightBudget::frame_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return frames_;
}

std::size_t InFlightBudget::parked_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return parked_.size();
}

bool InFlightBudget::TryGrantLocked(Account* account, std::uint64_t bytes) {
  assert(account->reserved_ == 0);
  if (taken_ + bytes <= budget_bytes_) {
    account->reserved_ = bytes;
    taken_ += bytes;
    return true;
  }
  if (account->held_ == 0 && past_budget_ticket_ == 0) {
    past_budget_ticket_ = ++last_ticket_;
    account->reserved_ticket_ = past_budget_ticket_;
    account->reserved_ = bytes;
    taken_ += bytes;
    return true;
  }
  return false;
}

std::vector<InFlightBudget::Account*> InFlightBudget::GrantParkedLocked() {
  std::vector<Account*> granted;
  const auto now = std::chrono::steady_clock::now();
  for (auto it = parked_.begin(); it != parked_.end();) {
    if (taken_ >= budget_bytes_ && past_budget_ticket_ != 0) break;
    Account* account = *it;
    if (!TryGrantLocked(account, account->wanted_)) {
      ++it;
      continue;
    }
    account->parked_ = false;
    account->wanted_ = 0;
    it = parked_.erase(it);
    if (metrics_ != nullptr) {
      metrics_->admission_wait_seconds().Observe(
          std::chrono::duration<double>(now - account->parked_since_).count());
    }
    granted.push_back(account);
  }
  return granted;
}

void InFlightBudget::EndTicketLocked(std::uint64_t ticket) {
  if (ticket != 0 && ticket == past_budget_ticket_) past_budget_ticket_ = 0;
}

void InFlightBudget::PublishLocked() {
  if (metrics_ != nullptr) {
    metrics_->in_flight_bytes().Set(static_cast<double>(frames_));
  }
}

void InFlightBudget::Notify(const std::vector<Account*>& granted) {
  for (Account* account : granted) account->on_granted_();
}

InFlightBudget::Account::Account(InFlightBudget* budget,
                                 std::function<void()> on_granted)
    : budget_(budget), on_granted_(std::move(on_granted)) {}

InFlightBudget::Account::~Account() {
  std::vector<Account*> granted;
  {
    std::lock_guard<std::mutex> lock(budget_->mu_);
    if (parked_) budget_->parked_.erase(parked_at_);
    budget_->taken_ -= reserved_ + held_;
    budget_->frames_ -= held_;
    budget_->EndTicketLocked(reserved_ticket_);
    budget_->EndTicketLocked(frame_ticket_);
    granted = budget_->GrantParkedLocked();
    budget_->PublishLocked();
  }
  Notify(granted);
}

bool InFlightBudget::Account::Reserve(std::uint64_t bytes) {
  std::lock_guard<std::mutex> lock(budget_->mu_);
  if (budget_->TryGrantLocked(this, bytes)) return true;
  parked_ = true;
  wanted_ = bytes;
  parked_since_ = std::chrono::steady_clock::now();
  parked_at_ = budget_->parked_.insert(budget_->parked_.end(), this);
  return false;
}

bool InFlightBudget::Account::Withdraw() {
  std::lock_guard<std::mutex> lock(budget_->mu_);
  if (!parked_) return false;
  budget_->parked_.erase(parked_at_);
  parked_ = false;
  wanted_ = 0;
  return true;
}

InFlightBudget::Charge InFlightBudget::Account::Commit(std::uint64_t bytes) {
  Charge charge;
  std::vector<Account*> granted;
  {
    std::lock_guard<std::mutex> lock(budget_->mu_);
    charge.bytes = bytes;
    charge.past_budget_ticket = reserved_ticket_;
    if (reserved_ticket_ != 0) frame_ticket_ = reserved_ticket_;
    reserved_ticket_ = 0;
    budget_->taken_ = budget_->taken_ - reserved_ + bytes;
    budget_->frames_ += bytes;
    held_ += bytes;
    const bool smaller = bytes < reserved_;
    reserved_ = 0;
    if (smaller) granted = budget_->GrantParkedLocked();
    budget_->PublishLocked();
  }
  Notify(granted);
  return charge;
}

void InFlightBudget::Account::CancelReservation() {
  std::vector<Account*> granted;
  {
    std::lock_guard<std::mutex> lock(budget_->mu_);
    budget_->taken_ -= reserved_;
    reserved_ = 0;
    budget_->EndTicketLocked(reserved_ticket_);
    reserved_ticket_ = 0;
    granted = budget_->GrantParkedLocked();
  }
  Notify(granted);
}

void InFlightBudget::Account::Reconstructed(const Charge& charge) {
  if (charge.past_budget_ticket == 0) return;
  std::vector<Account*> granted;
  {
    std::lock_guard<std::mutex> lock(budget_->mu_);
    budget_->EndTicketLocked(charge.past_budget_ticket);
    if (frame_ticket_ == charge.past_budget_ticket) frame_ticket_ = 0;
    granted = budget_->GrantParkedLocked();
  }
  Notify(granted);
}

void InFlightBudget::Account::Release(const Charge& charge) {
  std::vector<Account*> granted;
  {
    std::lock_guard<std::mutex> lock(budget_->mu_);
    assert(held_ >= charge.bytes);
    held_ -= charge.bytes;
    budget_->taken_ -= charge.bytes;
    budget_->frames_ -= charge.bytes;
    budget_->EndTicketLocked(charge.past_budget_ticket);
    if (frame_ticket_ == charge.past_budget_ticket) frame_ticket_ = 0;
    granted = budget_->GrantParkedLocked();
    budget_->PublishLocked();
  }
  Notify(granted);
}

}  // namespace tof::server
