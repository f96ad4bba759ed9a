#pragma once
// The gold frame a played frame is judged against: the 8-bit display frame (x^(1/γ), clamped,
// rounded; RGB) of a sample's gold render in the work directory. The encode stage's evaluation
// and the report stage both compare with exactly this.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace rayfold::compiler {

// Throws a bad-input error naming the file when the sample has no gold render or it is malformed.
std::vector<uint8_t> gold_display_frame(const std::filesystem::path& work_dir, size_t sample, float gamma);

}  // namespace rayfold::compiler
