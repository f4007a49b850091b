// The queue forecast (server/queue_forecast.h): positions in the order the
// scheduler takes jobs (owners taking turns, the running limit), and ETAs
// from the running jobs' ETAs and the queued jobs' costs at the rate.
#include "server/queue_forecast.h"

#include <gtest/gtest.h>

namespace chute::server {
namespace {

TEST(QueueForecast, OwnersTakeTurnsAndEtasAddUpOnOneWorker) {
  // alice's three, then bob's two; alice was served last, so bob first.
  const std::vector<ForecastQueued> queued = {
      {"a1", "alice", 100}, {"a2", "alice", 200}, {"a3", "alice", 100}, {"b1", "bob", 300}, {"b2", "bob", 100}};
  const auto f = forecast_queue(queued, {{"alice", 5.0}}, 1, "alice", 0, 10.0);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f.at("b1").position, 1);
  EXPECT_EQ(f.at("a1").position, 2);
  EXPECT_EQ(f.at("b2").position, 3);
  EXPECT_EQ(f.at("a2").position, 4);
  EXPECT_EQ(f.at("a3").position, 5);
  EXPECT_DOUBLE_EQ(f.at("b1").eta_seconds, 5.0);    // when the running job ends
  EXPECT_DOUBLE_EQ(f.at("a1").eta_seconds, 35.0);   // + b1's 300 at 10/s
  EXPECT_DOUBLE_EQ(f.at("b2").eta_seconds, 45.0);
  EXPECT_DOUBLE_EQ(f.at("a2").eta_seconds, 55.0);
  EXPECT_DOUBLE_EQ(f.at("a3").eta_seconds, 75.0);
}

TEST(QueueForecast, TheFirstFreeWorkerTakesTheNextJob) {
  const std::vector<ForecastQueued> queued = {{"q1", "u", 100}, {"q2", "u", 100}, {"q3", "u", 100}};
  // One worker busy for 30 s, one idle.
  const auto f = forecast_queue(queued, {{"u", 30.0}}, 2, "", 0, 10.0);
  EXPECT_DOUBLE_EQ(f.at("q1").eta_seconds, 0.0);
  EXPECT_DOUBLE_EQ(f.at("q2").eta_seconds, 10.0);
  EXPECT_DOUBLE_EQ(f.at("q3").eta_seconds, 20.0);
}

TEST(QueueForecast, AnOwnerAtTheRunningLimitWaitsForTheirOwnJobToEnd) {
  // Two workers, limit one running job each: alice's queued jobs wait for
  // her running one (20 s), though a worker is free now.
  const std::vector<ForecastQueued> queued = {{"a1", "alice", 100}, {"a2", "alice", 100}};
  const auto f = forecast_queue(queued, {{"alice", 20.0}}, 2, "", 1, 10.0);
  EXPECT_EQ(f.at("a1").position, 1);
  EXPECT_DOUBLE_EQ(f.at("a1").eta_seconds, 20.0);
  EXPECT_EQ(f.at("a2").position, 2);
  EXPECT_DOUBLE_EQ(f.at("a2").eta_seconds, 30.0);
}

TEST(QueueForecast, WithoutARateOrARunningEtaTheWaitIsUnknownButThePlaceIsNot) {
  const std::vector<ForecastQueued> queued = {{"q1", "u", 100}, {"q2", "v", 100}};
  auto f = forecast_queue(queued, {{"u", 5.0}}, 1, "", 0, 0.0);
  EXPECT_EQ(f.at("q1").position, 1);
  EXPECT_DOUBLE_EQ(f.at("q1").eta_seconds, 5.0);
  EXPECT_EQ(f.at("q2").position, 2);
  EXPECT_LT(f.at("q2").eta_seconds, 0);
  f = forecast_queue(queued, {{"u", -1}}, 1, "", 0, 10.0);
  EXPECT_LT(f.at("q1").eta_seconds, 0);
  EXPECT_LT(f.at("q2").eta_seconds, 0);
}

}  // namespace
}  // namespace chute::server
