#include "engine/core/command_line.h"

#include <cstdio>

#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rayfold::cli {

void add_common_options(CLI::App& app, CommonOptions& options) {
  app.set_help_all_flag("--help-all", "Show help for every subcommand");
  app.add_option("--device", options.device,
                 "Vulkan device: auto, cpu (lavapipe) or gpu; RAYFOLD_DEVICE sets the default")
      ->check(CLI::IsMember({"auto", "cpu", "gpu"}))
      ->capture_default_str();
  app.add_option("--log-level", options.log_level, "debug, info, warn, error or off (RAYFOLD_LOG)")
      ->check(CLI::IsMember({"debug", "info", "warn", "error", "off"}));
  app.add_flag("-v,--verbose", options.verbose, "Same as --log-level debug");
  app.add_flag("--validation", options.validation,
               "Enable the Vulkan validation layer (RAYFOLD_VALIDATION=1); any message fails the run");
}

int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    std::fputs(app.help("", CLI::AppFormatMode::All).c_str(), stdout);
    return 0;
  } catch (const CLI::ParseError& e) {
    std::string message = e.what();
    // CLI11 reports "a subcommand is required" for a misspelt one; name what was typed instead.
    if (const auto extra = app.remaining();
        !extra.empty() && app.get_subcommands().empty() && extra.front().rfind('-', 0) != 0)
      message = "unknown subcommand '" + extra.front() + "'";
    for (char& c : message)
      if (c == '\n') c = ' ';
    std::fprintf(stderr, "%s: error: %s (see --help)\n", app.get_name().c_str(), message.c_str());
    return exit_code(ErrorKind::Usage);
  }
}

void apply_log_options(const CommonOptions& options) {
  if (!options.log_level.empty()) log::set_level(log::parse_level(options.log_level));
  if (options.verbose) log::set_level(log::Level::Debug);
}

std::pair<uint32_t, uint32_t> parse_size(const std::string& text) {
  unsigned w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%u%c%u%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w == 0 || h == 0 ||
      w > 16384 || h > 16384)
    throw usage_error("--size {}: expected WIDTHxHEIGHT, e.g. 640x480", text);
  return {w, h};
}

}  // namespace rayfold::cli
