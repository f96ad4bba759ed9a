#pragma once
// Runs f, which must throw a rayfold::Error, and returns that error for its kind, file and text
// to be checked; a call that returns normally fails the test.

#include <gtest/gtest.h>

#include "engine/core/error.h"

namespace rayfold::test {

template <typename F>
Error expect_error(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e;
  }
  ADD_FAILURE() << "expected a rayfold::Error";
  return internal_error("no error");
}

}  // namespace rayfold::test
