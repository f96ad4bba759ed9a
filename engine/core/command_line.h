#pragma once
// What rayfold-compile and rayfold-play share on their command lines: the global options and
// CLI11's parse wrapped so that help exits 0 and every usage error exits 64 with one line.

#include <cstdint>
#include <string>
#include <utility>

#include <CLI/CLI.hpp>

namespace rayfold::cli {

struct CommonOptions {
  std::string device = "auto";  // auto|cpu|gpu, checked by gpu::parse_device_preference
  std::string log_level;        // empty: RAYFOLD_LOG or info
  bool verbose = false;
  bool validation = false;  // Vulkan validation layer; errors become exit code 70
};

void add_common_options(CLI::App& app, CommonOptions& options);

// Returns -1 when the program should go on, otherwise the exit code (0 after --help).
int parse(CLI::App& app, int argc, char** argv);

// Applies --log-level / --verbose.
void apply_log_options(const CommonOptions& options);

// "640x480" → (640, 480): a --size value, each side 1 … 16384; a usage Error otherwise.
std::pair<uint32_t, uint32_t> parse_size(const std::string& text);

}  // namespace rayfold::cli
