#include "engine/core/program.h"

#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <system_error>

#include "engine/core/error.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace rayfold {
namespace {

// The compiler builds and drops matrices and vectors of tens to hundreds of MiB per sample. glibc
// maps each allocation above 32 MiB afresh and unmaps it when freed, so every sample page-faulted
// its way through zeroed memory again: a third of the texture solve's time and most of its
// system time (docs/benchmarks.md, "Freed memory kept for reuse"). Kept in the heap, the
// next sample's buffers reuse it, for a peak resident memory about a quarter higher.
void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, -1);  // never give the heap's top back
#endif
}

}  // namespace

int run_program(std::string_view program, const std::function<int()>& body) {
  auto fail = [&](const std::string& message, int code) {
    std::fprintf(stderr, "%.*s: error: %s\n", static_cast<int>(program.size()), program.data(), message.c_str());
    return code;
  };
  keep_freed_memory();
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
