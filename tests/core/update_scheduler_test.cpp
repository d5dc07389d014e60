// When the sequential update runs and stores its viewpoint (paper III-B).
#include "sightline/core/update_scheduler.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace sightline::core {
namespace {

TEST(UpdateScheduler, DefaultsAreThePapers) {
  const UpdateScheduleOptions o;
  EXPECT_DOUBLE_EQ(o.min_distance_m, 1.0);
  EXPECT_DOUBLE_EQ(o.min_interval_s, 0.5);
  EXPECT_DOUBLE_EQ(o.viewpoint_spacing_m, 5.0);
  EXPECT_TRUE(validate(o).ok());
}

TEST(UpdateScheduler, ValidateNamesTheField) {
  UpdateScheduleOptions o;
  o.min_distance_m = -1;
  EXPECT_NE(validate(o).error().message.find("min_distance_m"), std::string::npos);
  o = {};
  o.min_interval_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(o).error().message.find("min_interval_s"), std::string::npos);
  o = {};
  o.viewpoint_spacing_m = 5000;
  EXPECT_NE(validate(o).error().message.find("viewpoint_spacing_m"), std::string::npos);
  EXPECT_THROW(UpdateScheduler{o}, std::invalid_argument);
}

TEST(UpdateScheduler, FirstPoseProcessesAndStores) {
  UpdateScheduler s;
  const ScheduleDecision d = s.offer(Vec3(3, 4, 0), 100.0);
  EXPECT_TRUE(d.process);
  EXPECT_TRUE(d.store_viewpoint);
}

TEST(UpdateScheduler, NeedsBothDistanceAndTime) {
  UpdateScheduler s;
  ASSERT_TRUE(s.offer(Vec3(0, 0, 0), 0.0).process);
  EXPECT_FALSE(s.offer(Vec3(0.99, 0, 0), 10.0).process);  // far in time, too close
  EXPECT_FALSE(s.offer(Vec3(3, 0, 0), 0.49).process);     // far enough, too soon
  EXPECT_TRUE(s.offer(Vec3(0, 1.0, 0), 0.5).process);     // exactly d_min and T_min
  // Measured from the last processed pose, not from the last offered one.
  EXPECT_FALSE(s.offer(Vec3(0, 1.5, 0), 5.0).process);
  EXPECT_TRUE(s.offer(Vec3(0, 2.0, 0), 5.0).process);
  // Time going backwards never processes.
  EXPECT_FALSE(s.offer(Vec3(0, 10, 0), 1.0).process);
  // Non-finite input never processes.
  EXPECT_FALSE(s.offer(Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0), 9.0).process);
  EXPECT_FALSE(s.offer(Vec3(0, 9, 0), std::numeric_limits<double>::infinity()).process);
}

TEST(UpdateScheduler, StoresAViewpointEveryDvpOfMotion) {
  // Walk a straight line in 0.25 m steps at 1 m/s: updates every metre,
  // viewpoints every 5 m.
  UpdateScheduler s;
  int processed = 0;
  int stored = 0;
  std::vector<double> stored_at;
  for (int i = 0; i <= 200; ++i) {
    const double x = 0.25 * i;
    const ScheduleDecision d = s.offer(Vec3(x, 0, 0), x);
    EXPECT_TRUE(!d.store_viewpoint || d.process);
    processed += d.process ? 1 : 0;
    if (d.store_viewpoint) {
      ++stored;
      stored_at.push_back(x);
    }
  }
  EXPECT_EQ(processed, 51);  // x = 0, 1, ..., 50
  EXPECT_EQ(stored, 11);     // x = 0, 5, ..., 50
  for (std::size_t k = 0; k < stored_at.size(); ++k) EXPECT_DOUBLE_EQ(stored_at[k], 5.0 * k);
}

TEST(UpdateScheduler, StoringWaitsForAPoseThatProcesses) {
  UpdateScheduleOptions o;
  o.min_distance_m = 1.0;
  o.viewpoint_spacing_m = 2.0;
  UpdateScheduler s(o);
  ASSERT_TRUE(s.offer(Vec3(0, 0, 0), 0.0).store_viewpoint);
  ASSERT_TRUE(s.offer(Vec3(1.5, 0, 0), 1.0).process);  // processed, not stored (1.5 < 2)
  // 2.2 m from the stored viewpoint but only 0.7 m from the last update.
  const ScheduleDecision wait = s.offer(Vec3(2.2, 0, 0), 2.0);
  EXPECT_FALSE(wait.process);
  EXPECT_FALSE(wait.store_viewpoint);
  const ScheduleDecision next = s.offer(Vec3(2.6, 0, 0), 3.0);
  EXPECT_TRUE(next.process);
  EXPECT_TRUE(next.store_viewpoint);
}

TEST(UpdateScheduler, DecideDoesNotRecord) {
  UpdateScheduler s;
  EXPECT_TRUE(s.decide(Vec3(0, 0, 0), 0.0).process);
  EXPECT_FALSE(s.has_processed());
  EXPECT_TRUE(s.decide(Vec3(0, 0, 0), 0.0).process);  // still the first
  s.record(Vec3(0, 0, 0), 0.0, true);
  EXPECT_FALSE(s.decide(Vec3(0.5, 0, 0), 1.0).process);
  s.reset();
  EXPECT_TRUE(s.decide(Vec3(0.5, 0, 0), 1.0).store_viewpoint);
}

}  // namespace
}  // namespace sightline::core
