#pragma once
// DIR/report.json: one JSON object with a section per stage (docs/report-format.md). Each
// stage replaces its own section and leaves the others as they are.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace rayfold::compiler {

nlohmann::json read_report(const std::filesystem::path& work_dir);  // {} if there is none yet
void update_report(const std::filesystem::path& work_dir, const std::string& section, const nlohmann::json& value);

}  // namespace rayfold::compiler
