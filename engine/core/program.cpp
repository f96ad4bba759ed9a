#include "engine/core/program.h"

#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <system_error>

#include "engine/core/error.h"

namespace rayfold {

int run_program(std::string_view program, const std::function<int()>& body) {
  auto fail = [&](const std::string& message, int code) {
    std::fprintf(stderr, "%.*s: error: %s\n", static_cast<int>(program.size()), program.data(), message.c_str());
    return code;
  };
  try {
    return body();
  } catch (const Error& e) {
    return fail(e.what(), exit_code(e.kind()));
  } catch (const std::bad_alloc&) {
    return fail("out of memory", exit_code(ErrorKind::Internal));
  } catch (const std::system_error& e) {
    // Vulkan-Hpp reports failed calls as system_errors in its own category; core stays
    // free of Vulkan by recognising the category by name.
    const bool vulkan = std::string_view(e.code().category().name()) == "vk::Result";
    return fail(e.what(), exit_code(vulkan ? ErrorKind::Device : ErrorKind::Internal));
  } catch (const std::exception& e) {
    return fail(std::string("internal error: ") + e.what(), exit_code(ErrorKind::Internal));
  } catch (...) {
    return fail("internal error: unknown exception", exit_code(ErrorKind::Internal));
  }
}

}  // namespace rayfold
