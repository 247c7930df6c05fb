#pragma once
// One server-wide budget for the bytes of frames read but not yet answered
// (--max-in-flight-bytes), shared by every Reconstruct stream.
//
// A stream asks for room before it starts a frame read (Reserve, with the
// largest request its geometry allows, since a read's size is known only
// once it is done), turns the reservation into the frame's raw request
// bytes when the read delivers it (Commit) and gives those back when the
// frame's result has been written (Release) or when its Account goes (the
// stream died). So the bytes taken, reservations plus frames, stay within
// the budget, and a stream that gets no room does not read: HTTP/2 flow
// control then holds its client back.
//
// Room is granted when
//   (a) the reservation fits: taken + bytes <= budget; or
//   (b) the account holds no frame and no other frame granted by (b) is
//       still waiting for its read or its reconstruction.
// (b) lets a single frame larger than the whole budget through when nothing
// else is in flight, and keeps any stream from waiting forever behind
// others that hold the budget (clients that stop reading their results
// hold their frames' bytes until they read again). Frames granted by (b)
// go one at a time, and a frame's raw bytes are freed once it is
// reconstructed (only its result waits), so the frame bytes in memory stay
// within the budget plus one frame. Its bytes still count as taken until
// its result is written, so taken can exceed the budget by one frame per
// stream that holds only such a frame.
//
// A request that gets no room is parked; parked requests are granted in
// the order they were parked, each as soon as one of the rules allows it,
// when bytes are given back. The grant is reported through the account's
// `on_granted` callback, run on the thread that gave the bytes back, after
// the budget's lock is released and before that call returns. So never
// call Commit, CancelReservation, Reconstructed or Release (or destroy an
// Account) while holding a lock that `on_granted` takes.
//
// Thread-safe. The budget must outlive its accounts.

#include <chrono>
#include <cstdint>
#include <functional>
#include <list>
#include <mutex>
#include <vector>

#include "tof/server/metrics.h"

namespace tof::server {

class InFlightBudget final {
 public:
  // `metrics` (may be null): tof_in_flight_bytes follows the committed
  // frame bytes; tof_admission_wait_seconds gets each parked request's
  // wait.
  InFlightBudget(std::uint64_t budget_bytes, Metrics* metrics);
  InFlightBudget(const InFlightBudget&) = delete;
  InFlightBudget& operator=(const InFlightBudget&) = delete;

  std::uint64_t budget_bytes() const { return budget_bytes_; }
  // Reservations plus committed frames, all accounts.
  std::uint64_t taken_bytes() const;
  // Committed frames only (tof_in_flight_bytes).
  std::uint64_t frame_bytes() const;
  std::size_t parked_count() const;

  // The bytes of one committed frame, as the stream must give them back.
  struct Charge {
    std::uint64_t bytes = 0;
    // Nonzero when the frame was granted by rule (b): it ends that grant
    // (Reconstructed, or Release if the frame is dropped first).
    std::uint64_t past_budget_ticket = 0;
  };

  // One stream's share: at most one request (parked, or granted and not
  // yet committed or cancelled) at a time, and any number of charges.
  class Account final {
   public:
    Account(InFlightBudget* budget, std::function<void()> on_granted);
    // Gives back everything still held. No on_granted may be pending: a
    // parked request must have been granted (and on_granted returned) or
    // withdrawn first.
    ~Account();
    Account(const Account&) = delete;
    Account& operator=(const Account&) = delete;

    // Asks for `bytes` of room for the next read. True: granted now (the
    // read may start). False: parked; on_granted runs once it is granted,
    // never from within this call.
    bool Reserve(std::uint64_t bytes);
    // Takes back a parked request (the stream no longer wants to read).
    // False when it was granted meanwhile: on_granted is then running or
    // about to, and the reservation must be cancelled after it.
    bool Withdraw();
    // The read delivered a request of `bytes`: the reservation becomes that
    // frame's charge (which may be more or less than was reserved).
    Charge Commit(std::uint64_t bytes);
    // The read ended without a request: the reservation is given back.
    void CancelReservation();
    // The frame of `charge` has been reconstructed: its raw bytes are gone,
    // so a frame granted by rule (b) lets the next one through.
    void Reconstructed(const Charge& charge);
    // The frame's result was written (or the frame is dropped).
    void Release(const Charge& charge);

   private:
    friend class InFlightBudget;
    InFlightBudget* const budget_;
    const std::function<void()> on_granted_;
    // Guarded by budget_->mu_.
    std::uint64_t held_ = 0;      // committed frames
    std::uint64_t reserved_ = 0;  // the granted request, not yet committed
    // Rule (b) tickets (0 = none): of reserved_, and of a committed frame
    // not yet reconstructed (at most one, since rule (b) needs held_ == 0).
    std::uint64_t reserved_ticket_ = 0;
    std::uint64_t frame_ticket_ = 0;
    std::uint64_t wanted_ = 0;  // the parked request
    bool parked_ = false;
    std::chrono::steady_clock::time_point parked_since_;
    std::list<Account*>::iterator parked_at_;
  };

 private:
  // Grants `account` `bytes` if a rule allows it.
  bool TryGrantLocked(Account* account, std::uint64_t bytes);
  // Grants parked requests in order; returns the accounts to notify.
  std::vector<Account*> GrantParkedLocked();
  void EndTicketLocked(std::uint64_t ticket);
  void GiveBackLocked(std::uint64_t bytes);
  void PublishLocked();
  static void Notify(const std::vector<Account*>& granted);

  const std::uint64_t budget_bytes_;
  Metrics* const metrics_;
  mutable std::mutex mu_;
  std::uint64_t taken_ = 0;
  std::uint64_t frames_ = 0;
  // The rule (b) grant in progress (0 = none) and the last one issued.
  std::uint64_t past_budget_ticket_ = 0;
  std::uint64_t last_ticket_ = 0;
  std::list<Account*> parked_;
};

}  // namespace tof::server
