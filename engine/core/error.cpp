#include "engine/core/error.h"

namespace rayfold {

int exit_code(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::Usage: return 64;     // EX_USAGE
    case ErrorKind::BadInput: return 65;  // EX_DATAERR
    case ErrorKind::Device: return 69;    // EX_UNAVAILABLE
    case ErrorKind::Internal: return 70;  // EX_SOFTWARE
  }
  return 70;
}

Error::Error(ErrorKind kind, std::string what) : std::runtime_error(what), kind_(kind), what_(std::move(what)) {
  refresh_message();
}

Error& Error::in_file(std::string_view path) {
  if (!file_) file_ = std::string(path);
  refresh_message();
  return *this;
}

Error& Error::for_object(std::string_view name) {
  if (!object_) object_ = std::string(name);
  refresh_message();
  return *this;
}

Error& Error::at_sample(int64_t index) {
  if (!sample_) sample_ = index;
  refresh_message();
  return *this;
}

void Error::refresh_message() {
  std::string context;
  auto add = [&](const std::string& part) { context += (context.empty() ? "" : ", ") + part; };
  if (file_) add(fmt::format("file '{}'", *file_));
  if (object_) add(fmt::format("object '{}'", *object_));
  if (sample_) add(fmt::format("sample {}", *sample_));
  std::string message = context.empty() ? what_ : fmt::format("{} ({})", what_, context);
  // One line, always: a message that embeds a parser's multi-line text is folded.
  for (char& c : message)
    if (c == '\n' || c == '\r') c = ' ';
  static_cast<std::runtime_error&>(*this) = std::runtime_error(message);
}

}  // namespace rayfold
