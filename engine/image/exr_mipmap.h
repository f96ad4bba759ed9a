#pragma once
// Textures with their whole MIP chain in one file: inferred textures keep every level the solve
// produced (a column of A is a texel of any level:
// docs/design.md, "Rendering matrix and capture"), so the player samples exactly what was solved
// for instead of a chain it would rebuild by its own filter.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "engine/image/image.h"

namespace rayfold {

// A texture with its MIP chain as one tiled OpenEXR file (MIPMAP_LEVELS, ROUND_DOWN, 32-bit float), level 0 first.
struct MipmapExr {
  std::vector<Image> levels;  // level l is max(1, w>>l) × max(1, h>>l); the chain goes down to 1×1
  std::map<std::string, std::string>
      attributes;  // string header attributes (keys without any prefix; stored as "rayfold/<key>")
};

// Channels "R","G","B" (and "A" when write_alpha), ZIP-compressed (lossless). Atomic: the file is
// complete or absent. Wrong level sizes or non-finite values are an internal_error.
void write_mipmap_exr(const std::filesystem::path& path, const MipmapExr& texture, bool write_alpha = false);

// Throws BadInput naming the file for a missing, truncated or corrupt file, one that is not a
// single-part tiled MIP-mapped file, non-finite values, or missing R/G/B; alpha reads as 1 when
// absent. String attributes other than "rayfold/<key>" ones are not returned.
MipmapExr read_mipmap_exr(const std::filesystem::path& path);

}  // namespace rayfold
