#include "tests/support/test_content.h"

#include "tests/support/test_paths.h"
#include "tests/support/tiny_space.h"

namespace rayfold::test {
namespace {

// Blocks of 2×2 give each grid several blocks, so a path crosses block boundaries.
std::string space_text() { return tiny_demo_space({.block_views = 2, .block_lights = 2}); }

}  // namespace

TestContent test_content(std::string* error) {
  const CachedWork cached =
      cached_work("player", space_text(), {"all {space} --work {work} -o {dir}/content.rfpack --ratio 16"});
  if (!cached.ready && error) *error = cached.output;
  return {cached.ready ? cached.dir / "content.rfpack" : std::filesystem::path(), cached.space, cached.work};
}

}  // namespace rayfold::test
