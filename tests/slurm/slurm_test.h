// A test fixture with a private single-node Slurm of its own
// (slurm_cluster.h), whose daemons' logs are printed when the test fails,
// and the chuted flags that point chuted at it.
#pragma once

#include <gtest/gtest.h>

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "tests/slurm/slurm_cluster.h"

namespace chute::test_support {

// The Slurm executor, polling and reporting often enough for a test.
inline const std::vector<std::string> kSlurmFlags = {"--executor",          "slurm", "--slurm-poll-interval", "0.5",
                                                     "--progress-interval", "0.2",   "--histogram-interval",  "0.5"};

class SlurmClusterTest : public ::testing::Test {
 protected:
  void SetUp() override { cluster_ = std::make_unique<SlurmCluster>(); }
  void TearDown() override {
    if (HasFailure()) std::cerr << cluster_->logs();
    cluster_.reset();
  }
  std::unique_ptr<SlurmCluster> cluster_;
};

}  // namespace chute::test_support
