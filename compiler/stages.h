#pragma once
// The stages of rayfold-compile, one file each; main.cpp parses the command line and calls them.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>

#include "engine/gpu/context.h"

namespace rayfold::compiler {

struct GlobalOptions {
  gpu::ContextOptions device;
};

// `space`: loads the space and its scene, checks they fit together, prints a summary.
int run_space(const std::filesystem::path& space_file);

struct PreviewOptions {
  std::filesystem::path space_file;
  std::filesystem::path out_dir;
  std::string samples = "0";           // a sample list, e.g. "0-3,9"
  std::optional<int> width, height;    // default: the space's image size
};
// `preview`: rasterizes the scene at parameter samples to PNGs and writes preview.json.
int run_preview(const GlobalOptions& global, const PreviewOptions& options);

}  // namespace rayfold::compiler
