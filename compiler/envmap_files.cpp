#include "compiler/envmap_files.h"

#include <cmath>

#include <fmt/format.h>

#include "compiler/work_dir.h"
#include "engine/core/error.h"

namespace rayfold::compiler {
namespace {

constexpr const char* kShapeNames[] = {"box", "sphere", "ellipsoid"};

glm::vec3 vec3_from(const nlohmann::json& j, const std::filesystem::path& file) {
  const glm::vec3 v(j.at(0).get<float>(), j.at(1).get<float>(), j.at(2).get<float>());
  if (j.size() != 3 || !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
    throw bad_input("an impostor's vector is not three finite numbers").in_file(file.string());
  return v;
}

}  // namespace

std::filesystem::path environment_map_path(const std::filesystem::path& work_dir, size_t sample,
                                           const std::string& object, const char* layer) {
  return sample_paths(work_dir, sample).dir / "envmap" / fmt::format("{}.{}.exr", object, layer);
}

std::filesystem::path environment_stats_path(const std::filesystem::path& work_dir, size_t sample) {
  return sample_paths(work_dir, sample).dir / "envmap" / "stats.json";
}

nlohmann::json impostor_json(const Impostor& i) {
  return {{"shape", kShapeNames[size_t(i.shape)]},
          {"center", {i.center.x, i.center.y, i.center.z}},
          {"half_extent", {i.half_extent.x, i.half_extent.y, i.half_extent.z}},
          {"origin", {i.origin.x, i.origin.y, i.origin.z}}};
}

Impostor impostor_from_json(const std::string& text, const std::filesystem::path& file) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    Impostor i;
    const std::string shape = j.at("shape").get<std::string>();
    size_t s = 0;
    while (s < 3 && shape != kShapeNames[s]) ++s;
    if (s == 3) throw bad_input("unknown impostor shape '{}'", shape).in_file(file.string());
    i.shape = ImpostorShape(s);
    i.center = vec3_from(j.at("center"), file);
    i.half_extent = vec3_from(j.at("half_extent"), file);
    i.origin = vec3_from(j.at("origin"), file);
    return i;
  } catch (const nlohmann::json::exception& e) {
    throw bad_input("malformed impostor attribute: {}", e.what()).in_file(file.string());
  }
}

}  // namespace rayfold::compiler
