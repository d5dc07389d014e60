#pragma once

#include <gtest/gtest.h>

/// Fails the test with the error's message unless the core::Status or
/// core::Result `s` is ok.
#define SIGHTLINE_EXPECT_OK(s)                                                  \
  do {                                                                          \
    const auto& status_ = (s);                                                  \
    EXPECT_TRUE(status_.ok()) << (status_.ok() ? "" : status_.error().message); \
  } while (0)
