// The server-wide budget for frames in flight: reservations, commits and
// releases; parking and the order of grants; rule (b) for a frame past a
// full budget (one at a time, ended by reconstruction); everything given
// back when an account goes; the metrics it publishes.

#include "tof/server/in_flight_budget.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

namespace tof::server {
namespace {

constexpr std::uint64_t kBudget = 100;

// An account that records its grants.
struct Stream {
  explicit Stream(InFlightBudget* budget)
      : account(budget, [this] { ++grants; }) {}
  int grants = 0;
  InFlightBudget::Account account;
};

class InFlightBudgetTest : public ::testing::Test {
 protected:
  Metrics metrics_{"test", "generic"};
  InFlightBudget budget_{kBudget, &metrics_};
};

TEST_F(InFlightBudgetTest,
       ReservationsThatFitAreGrantedAndCommitsCountTheFrame) {
  Stream a(&budget_);
  ASSERT_TRUE(a.account.Reserve(60));
  EXPECT_EQ(budget_.taken_bytes(), 60u);
  EXPECT_EQ(budget_.frame_bytes(), 0u);  // a reservation is no frame yet
  const InFlightBudget::Charge charge = a.account.Commit(40);  // smaller
  EXPECT_EQ(charge.bytes, 40u);
  EXPECT_EQ(charge.past_budget_ticket, 0u);
  EXPECT_EQ(budget_.taken_bytes(), 40u);
  EXPECT_EQ(budget_.frame_bytes(), 40u);
  EXPECT_EQ(metrics_.in_flight_bytes().Value(), 40.0);
  ASSERT_TRUE(a.account.Reserve(60));  // 40 + 60 = the budget: fits
  a.account.CancelReservation();
  EXPECT_EQ(budget_.taken_bytes(), 40u);
  a.account.Release(charge);
  EXPECT_EQ(budget_.taken_bytes(), 0u);
  EXPECT_EQ(metrics_.in_flight_bytes().Value(), 0.0);
  EXPECT_EQ(a.grants, 0);  // never parked
}

TEST_F(InFlightBudgetTest, AFullBudgetParksAndGivingBackGrantsTheParked) {
  Stream holder(&budget_);
  ASSERT_TRUE(holder.account.Reserve(90));
  const InFlightBudget::Charge held = holder.account.Commit(90);
  Stream first(&budget_);
  ASSERT_TRUE(first.account.Reserve(10));  // 90 + 10 fits
  first.account.Commit(10);
  // Both hold something, so rule (b) does not apply: they wait.
  ASSERT_FALSE(first.account.Reserve(30));
  Stream second(&budget_);
  ASSERT_TRUE(second.account.Reserve(1));  // holds nothing: rule (b)
  EXPECT_EQ(budget_.parked_count(), 1u);
  const InFlightBudget::Charge past = second.account.Commit(1);
  second.account.Reconstructed(past);
  ASSERT_FALSE(second.account.Reserve(1));  // holds a frame now
  EXPECT_EQ(budget_.parked_count(), 2u);
  EXPECT_EQ(first.grants + second.grants, 0);
  holder.account.Release(held);  // 11 taken: both fit now
  EXPECT_EQ(first.grants, 1);
  EXPECT_EQ(second.grants, 1);
  EXPECT_EQ(budget_.parked_count(), 0u);
  EXPECT_EQ(budget_.taken_bytes(), 10u + 1u + 30u + 1u);
}

// Grants are first fit in parking order: a small request that fits passes
// a big one that does not, which gets its room once enough is given back.
TEST_F(InFlightBudgetTest, AParkedRequestThatFitsPassesOneThatDoesNot) {
  Stream holder1(&budget_);
  Stream holder2(&budget_);
  ASSERT_TRUE(holder1.account.Reserve(30));
  const InFlightBudget::Charge held1 = holder1.account.Commit(30);
  ASSERT_TRUE(holder2.account.Reserve(40));
  const InFlightBudget::Charge held2 = holder2.account.Commit(40);
  Stream big(&budget_);
  Stream small(&budget_);
  ASSERT_TRUE(big.account.Reserve(10));
  big.account.Commit(10);
  ASSERT_TRUE(small.account.Reserve(10));
  small.account.Commit(10);
  ASSERT_FALSE(big.account.Reserve(50));    // 90 + 50 > 100
  ASSERT_FALSE(small.account.Reserve(15));  // 90 + 15 > 100
  holder1.account.Release(held1);           // 60 taken
  EXPECT_EQ(big.grants, 0);                 // 60 + 50 > 100
  EXPECT_EQ(small.grants, 1);               // 60 + 15 fits
  holder2.account.Release(held2);           // 35 taken
  EXPECT_EQ(big.grants, 1);
  EXPECT_EQ(budget_.taken_bytes(), 85u);
}

TEST_F(InFlightBudgetTest,
       AFrameLargerThanTheBudgetPassesWhenNothingIsInFlight) {
  Stream a(&budget_);
  ASSERT_TRUE(a.account.Reserve(5 * kBudget));
  const InFlightBudget::Charge charge = a.account.Commit(5 * kBudget);
  EXPECT_NE(charge.past_budget_ticket, 0u);
  EXPECT_EQ(budget_.frame_bytes(), 5 * kBudget);
  a.account.Reconstructed(charge);
  a.account.Release(charge);
  EXPECT_EQ(budget_.taken_bytes(), 0u);
}

// Rule (b): a stream holding nothing passes a budget others hold, one such
// frame at a time; its reconstruction lets the next one through.
TEST_F(InFlightBudgetTest, StreamsHoldingNothingPassAFullBudgetOneAtATime) {
  Stream stuck(&budget_);  // a client that never reads its results
  ASSERT_TRUE(stuck.account.Reserve(kBudget));
  stuck.account.Commit(kBudget);
  Stream a(&budget_);
  Stream b(&budget_);
  ASSERT_TRUE(a.account.Reserve(30));   // past the budget, by rule (b)
  ASSERT_FALSE(b.account.Reserve(30));  // the one rule (b) grant is taken
  const InFlightBudget::Charge a_frame = a.account.Commit(30);
  ASSERT_NE(a_frame.past_budget_ticket, 0u);
  EXPECT_EQ(b.grants, 0);  // still waiting: a's frame is not reconstructed
  a.account.Reconstructed(a_frame);
  EXPECT_EQ(b.grants, 1);  // its raw bytes are gone: the next may pass
  EXPECT_EQ(budget_.taken_bytes(), kBudget + 30u + 30u);
  // a holds a frame now, so it waits for room like everyone else.
  ASSERT_FALSE(a.account.Reserve(30));
  const InFlightBudget::Charge b_frame = b.account.Commit(30);
  b.account.Reconstructed(b_frame);
  EXPECT_EQ(a.grants, 0);
  a.account.Release(a_frame);  // holds nothing again: rule (b) lets it in
  EXPECT_EQ(a.grants, 1);
}

TEST_F(InFlightBudgetTest, CancellingAPastBudgetReservationLetsTheNextThrough) {
  Stream stuck(&budget_);
  ASSERT_TRUE(stuck.account.Reserve(kBudget));
  stuck.account.Commit(kBudget);
  Stream a(&budget_);
  Stream b(&budget_);
  ASSERT_TRUE(a.account.Reserve(30));
  ASSERT_FALSE(b.account.Reserve(30));
  a.account.CancelReservation();  // e.g. the client half-closed
  EXPECT_EQ(b.grants, 1);
}

TEST_F(InFlightBudgetTest, WithdrawTakesBackAParkedRequest) {
  Stream holder(&budget_);
  ASSERT_TRUE(holder.account.Reserve(kBudget));
  const InFlightBudget::Charge held = holder.account.Commit(kBudget);
  Stream a(&budget_);
  ASSERT_TRUE(a.account.Reserve(10));  // rule (b)
  a.account.Commit(10);
  ASSERT_FALSE(a.account.Reserve(10));
  EXPECT_TRUE(a.account.Withdraw());
  EXPECT_FALSE(a.account.Withdraw());  // nothing parked any more
  holder.account.Release(held);
  EXPECT_EQ(a.grants, 0);
  EXPECT_EQ(budget_.parked_count(), 0u);
}

TEST_F(InFlightBudgetTest, AnAccountThatGoesGivesBackEverythingAndWakesOthers) {
  Stream waiting(&budget_);
  {
    Stream dying(&budget_);
    ASSERT_TRUE(dying.account.Reserve(kBudget));
    dying.account.Commit(kBudget);             // a frame never answered
    ASSERT_TRUE(waiting.account.Reserve(10));  // rule (b)
    waiting.account.Commit(10);
    ASSERT_FALSE(waiting.account.Reserve(50));
    ASSERT_FALSE(dying.account.Reserve(50));  // parked as it dies
  }
  EXPECT_EQ(waiting.grants, 1);
  EXPECT_EQ(budget_.taken_bytes(), 10u + 50u);
  EXPECT_EQ(budget_.frame_bytes(), 10u);
  EXPECT_EQ(budget_.parked_count(), 0u);
  EXPECT_EQ(metrics_.in_flight_bytes().Value(), 10.0);
}

TEST_F(InFlightBudgetTest, ParkedWaitsAreObserved) {
  Stream holder(&budget_);
  ASSERT_TRUE(holder.account.Reserve(kBudget));
  const InFlightBudget::Charge held = holder.account.Commit(kBudget);
  Stream a(&budget_);
  ASSERT_TRUE(a.account.Reserve(1));
  a.account.Commit(1);
  ASSERT_FALSE(a.account.Reserve(1));
  holder.account.Release(held);
  ASSERT_EQ(a.grants, 1);
  EXPECT_EQ(metrics_.admission_wait_seconds().Collect().histogram.sample_count,
            1u);
}

}  // namespace
}  // namespace tof::server
