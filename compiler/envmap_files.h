#pragma once
// The envmap stage's files in the work directory, which encode reads back: per sample
// DIR/samples/<i>/envmap/<object>.{local,distant}.exr (cube-map EXRs whose `impostor` attribute
// is the map's impostor as JSON) and stats.json (written at every sample the stage ran).

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/scene/impostor.h"

namespace rayfold::compiler {

std::filesystem::path environment_map_path(const std::filesystem::path& work_dir, size_t sample,
                                           const std::string& object, const char* layer);
std::filesystem::path environment_stats_path(const std::filesystem::path& work_dir, size_t sample);

nlohmann::json impostor_json(const Impostor& impostor);
// Bad input naming `file` for anything that is not what impostor_json writes.
Impostor impostor_from_json(const std::string& text, const std::filesystem::path& file);

}  // namespace rayfold::compiler
