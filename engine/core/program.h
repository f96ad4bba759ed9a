#pragma once
// The frame of every Rayfold executable: run the body, turn any failure into one line on
// stderr and the exit code documented in docs/cli.md, never a crash.

#include <functional>
#include <string_view>

namespace rayfold {

int run_program(std::string_view program, const std::function<int()>& body);

}  // namespace rayfold
