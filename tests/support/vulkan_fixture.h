#pragma once
// Every lavapipe test runs with the validation layer on; any warning or error it reports,
// including those raised while the device is torn down, fails the test.

#include <memory>
#include <optional>

#include <gtest/gtest.h>

#include "engine/gpu/context.h"

namespace rayfold::test {

class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    log_ = std::make_shared<gpu::ValidationLog>();
    gpu::ContextOptions options;
    options.device = gpu::DevicePreference::Cpu;
    options.validation = true;
    options.validation_log = log_;
    context_.emplace(options);
  }

  void TearDown() override {
    release_resources();
    context_.reset();
    for (const auto& m : log_->messages()) ADD_FAILURE() << m;
    EXPECT_EQ(log_->count(), 0u) << "the validation layer reported problems";
  }

  // Tests holding device objects as members release them here, before the device goes.
  virtual void release_resources() {}

  gpu::Context& context() { return *context_; }

  std::shared_ptr<gpu::ValidationLog> log_;
  std::optional<gpu::Context> context_;
};

}  // namespace rayfold::test
