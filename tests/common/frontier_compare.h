#pragma once

// Exact field-by-field comparison of frontier summaries (gtest
// expectations), shared by the wire and storage tests: both carry doubles
// unchanged (CDR and SQLite REAL), so equality is exact.

#include <gtest/gtest.h>

#include "sightline/core/frontier_summary.h"

namespace sightline::testing {

inline void expect_same_frontier(const core::FrontierSummary& a, const core::FrontierSummary& b) {
  EXPECT_EQ(a.owner, b.owner);
  EXPECT_EQ(a.uid, b.uid);
  EXPECT_EQ(a.version, b.version);
  EXPECT_TRUE(a.gaussian.mean == b.gaussian.mean);
  EXPECT_TRUE(a.gaussian.covariance == b.gaussian.covariance);
  EXPECT_EQ(a.area_m2, b.area_m2);
  EXPECT_EQ(a.reward, b.reward);
  ASSERT_EQ(a.observer.has_value(), b.observer.has_value());
  if (a.observer) {
    EXPECT_TRUE(*a.observer == *b.observer);
  }
  EXPECT_EQ(a.anchor, b.anchor);
  EXPECT_EQ(a.updated_s, b.updated_s);
}

}  // namespace sightline::testing
