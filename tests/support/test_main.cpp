// gtest's main for every Rayfold test binary: quiet logging unless RAYFOLD_LOG says otherwise.
#include <cstdlib>

#include <gtest/gtest.h>

#include "engine/core/log.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (!std::getenv("RAYFOLD_LOG")) rayfold::log::set_level(rayfold::log::Level::Warn);
  return RUN_ALL_TESTS();
}
