#include "engine/core/log.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "engine/core/error.h"

namespace rayfold::log {
namespace {

Level initial_level() {
  const char* env = std::getenv("RAYFOLD_LOG");
  if (!env || !*env) return Level::Info;
  try {
    return parse_level(env);
  } catch (const Error&) {
    return Level::Info;
  }
}

std::atomic<Level>& current() {
  static std::atomic<Level> level{initial_level()};
  return level;
}

std::mutex& output_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

void set_level(Level level) { current().store(level); }
Level level() { return current().load(std::memory_order_relaxed); }

Level parse_level(std::string_view name) {
  if (name == "debug") return Level::Debug;
  if (name == "info") return Level::Info;
  if (name == "warn") return Level::Warn;
  if (name == "error") return Level::Error;
  if (name == "off") return Level::Off;
  throw usage_error("unknown log level '{}' (expected debug, info, warn, error or off)", name);
}

void write(Level level, std::string_view message) {
  static constexpr const char* prefix[] = {"debug: ", "", "warning: ", "error: ", ""};
  std::lock_guard lock(output_mutex());
  std::fprintf(stderr, "%s%.*s\n", prefix[static_cast<int>(level)], static_cast<int>(message.size()), message.data());
}

}  // namespace rayfold::log
