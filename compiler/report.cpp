#include "compiler/report.h"

#include "engine/core/error.h"
#include "engine/core/file_io.h"

namespace rayfold::compiler {
namespace fs = std::filesystem;

constexpr int kReportVersion = 1;

nlohmann::json read_report(const fs::path& work_dir) {
  const fs::path path = work_dir / "report.json";
  if (!fs::exists(path)) return nlohmann::json::object();
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(read_text_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw bad_input("report is not valid JSON: {}", e.what()).in_file(path.string());
  }
  if (!report.is_object() || report.value("version", 0) != kReportVersion)
    throw bad_input("report has an unknown version (expected {})", kReportVersion).in_file(path.string());
  return report;
}

void update_report(const fs::path& work_dir, const std::string& section, const nlohmann::json& value) {
  nlohmann::json report = read_report(work_dir);
  report["version"] = kReportVersion;
  report[section] = value;
  write_text_file_atomic(work_dir / "report.json", report.dump(2) + "\n");
}

}  // namespace rayfold::compiler
