#include "engine/trace/texture_tracer.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <optional>
#include <span>
#include <utility>

#include <glm/common.hpp>
#include <glm/vec2.hpp>

#include "engine/core/error.h"
#include "engine/trace/camera.h"
#include "engine/trace/surface_tracer.h"

namespace rayfold {
namespace {

constexpr uint32_t kTileSize = 16;

// Mixed into the seed so a texel's random streams are not those of the pixel with the same
// coordinates in a gold render of the same seed: the two estimates are compared.
constexpr uint64_t kTextureSeedSalt = 0x54657874757265ull;

// Texture coordinates this many texels or more from the texture's origin are refused: beyond
// it the texel-space cells no longer fit 32 bits.
constexpr double kMaxTexelCoordinate = 1 << 30;

// The most (texel, triangle) pairs the footprint table may hold (12 bytes each): a guard
// against texture coordinates that repeat the texture absurdly often over a triangle.
constexpr size_t kMaxFootprintEntries = size_t{1} << 27;

// A triangle in texel space: p = a + b1·e1 + b2·e2, with Embree's barycentrics (b1, b2).
struct TexelTriangle {
  glm::dvec2 a{0.0}, e1{0.0}, e2{0.0};
  double inverse_determinant = 0.0;  // 0: no texture area, the triangle covers nothing

  // The barycentrics of p, with the gradients that conservative cell tests need.
  glm::dvec2 barycentrics(glm::dvec2 p) const {
    const glm::dvec2 d = p - a;
    return {(d.x * e2.y - d.y * e2.x) * inverse_determinant, (e1.x * d.y - e1.y * d.x) * inverse_determinant};
  }
  static bool inside(glm::dvec2 b) { return b.x >= 0.0 && b.y >= 0.0 && b.x + b.y <= 1.0; }

  // Whether the unit cell with corner `cell` might overlap the triangle: every barycentric, a
  // linear function, reaches 0 somewhere in it (its maximum over a box is at the centre plus
  // half the gradient's L1 norm). A small margin keeps the test conservative under rounding.
  bool may_overlap(glm::dvec2 cell) const {
    const glm::dvec2 g1 = glm::dvec2(e2.y, -e2.x) * inverse_determinant;
    const glm::dvec2 g2 = glm::dvec2(-e1.y, e1.x) * inverse_determinant;
    const glm::dvec2 g0 = -(g1 + g2);
    const glm::dvec2 b = barycentrics(cell + glm::dvec2(0.5));
    const double margin = 1e-9;
    auto reach = [](glm::dvec2 g) { return 0.5 * (std::abs(g.x) + std::abs(g.y)); };
    return b.x + reach(g1) >= -margin && b.y + reach(g2) >= -margin && 1.0 - b.x - b.y + reach(g0) >= -margin;
  }
};

// A triangle that may cover part of a texel, and the unwrapped texel-space cell where it does
// (repeat addressing maps cells (x + k·width, y + l·height) all onto texel (x, y)).
struct FootprintEntry {
  uint32_t triangle;
  int32_t cell_x, cell_y;
};

// For every texel, the triangles of the mesh that may cover part of it, in triangle order:
// the mesh rasterized conservatively in texel space, so the first entry that contains a
// subsample is the first triangle in index order that does.
class TexelFootprints {
 public:
  TexelFootprints(const Mesh& mesh, std::span<const glm::vec2> coordinates, uint32_t width, uint32_t height)
      : width_(width), height_(height) {
    const glm::dvec2 size(width, height);
    const size_t triangle_count = mesh.indices.size() / 3;
    triangles_.resize(triangle_count);
    for (size_t t = 0; t < triangle_count; ++t) {
      const glm::dvec2 p0 = glm::dvec2(coordinates[mesh.indices[3 * t]]) * size;
      const glm::dvec2 p1 = glm::dvec2(coordinates[mesh.indices[3 * t + 1]]) * size;
      const glm::dvec2 p2 = glm::dvec2(coordinates[mesh.indices[3 * t + 2]]) * size;
      TexelTriangle& tri = triangles_[t];
      tri.a = p0;
      tri.e1 = p1 - p0;
      tri.e2 = p2 - p0;
      const double determinant = tri.e1.x * tri.e2.y - tri.e1.y * tri.e2.x;
      tri.inverse_determinant = determinant != 0.0 ? 1.0 / determinant : 0.0;
    }

    // The cells visited are those of each triangle's bounding box; refuse before visiting them
    // if even the boxes are beyond what the table may hold.
    double box_cells = 0.0;
    for (const TexelTriangle& tri : triangles_) {
      if (tri.inverse_determinant == 0.0) continue;
      const auto [lo, hi] = cell_bounds(tri);
      box_cells += (hi.x - lo.x + 1.0) * (hi.y - lo.y + 1.0);
    }
    if (box_cells > 4.0 * static_cast<double>(kMaxFootprintEntries))
      throw internal_error("the texture coordinates repeat a {}x{} texture too often over the triangles ({} texels)",
                           width, height, box_cells);

    // Two passes over the same cells: count per texel, then fill, so the table is one array.
    offsets_.assign(static_cast<size_t>(width) * height + 1, 0);
    for_each_cell([&](uint32_t, int64_t x, int64_t y) { ++offsets_[texel_index(x, y) + 1]; });
    for (size_t i = 1; i < offsets_.size(); ++i) offsets_[i] += offsets_[i - 1];
    if (offsets_.back() > kMaxFootprintEntries)
      throw internal_error("the texture coordinates put {} triangle pieces on a {}x{} texture; at most {} fit",
                           offsets_.back(), width, height, kMaxFootprintEntries);
    entries_.resize(offsets_.back());
    std::vector<size_t> next(offsets_.begin(), offsets_.end() - 1);
    for_each_cell([&](uint32_t t, int64_t x, int64_t y) {
      entries_[next[texel_index(x, y)]++] = FootprintEntry{t, static_cast<int32_t>(x), static_cast<int32_t>(y)};
    });
  }

  // The first triangle (in index order) containing the point at `offset` ∈ [0,1)² within
  // texel (x, y), and its barycentrics there.
  std::optional<std::pair<int, glm::vec2>> find(uint32_t x, uint32_t y, glm::vec2 offset) const {
    const size_t texel = static_cast<size_t>(y) * width_ + x;
    for (size_t i = offsets_[texel]; i < offsets_[texel + 1]; ++i) {
      const FootprintEntry& e = entries_[i];
      const TexelTriangle& tri = triangles_[e.triangle];
      const glm::dvec2 p = glm::dvec2(e.cell_x, e.cell_y) + glm::dvec2(offset);
      const glm::dvec2 b = tri.barycentrics(p);
      if (TexelTriangle::inside(b)) return std::make_pair(static_cast<int>(e.triangle), glm::vec2(b));
    }
    return std::nullopt;
  }

 private:
  size_t texel_index(int64_t x, int64_t y) const {
    const int64_t w = width_, h = height_;
    return static_cast<size_t>(((y % h) + h) % h) * width_ + static_cast<size_t>(((x % w) + w) % w);
  }

  // The first and last cell of the triangle's bounding box.
  static std::pair<glm::dvec2, glm::dvec2> cell_bounds(const TexelTriangle& tri) {
    const glm::dvec2 p1 = tri.a + tri.e1, p2 = tri.a + tri.e2;
    return {glm::floor(glm::min(tri.a, glm::min(p1, p2))), glm::floor(glm::max(tri.a, glm::max(p1, p2)))};
  }

  // Calls visit(triangle, cell x, cell y) for every texel-space cell each triangle with texture
  // area may overlap, triangles in index order.
  template <typename Visit>
  void for_each_cell(Visit&& visit) const {
    for (size_t t = 0; t < triangles_.size(); ++t) {
      const TexelTriangle& tri = triangles_[t];
      if (tri.inverse_determinant == 0.0) continue;
      const auto [lo, hi] = cell_bounds(tri);
      for (auto y = static_cast<int64_t>(lo.y); y <= static_cast<int64_t>(hi.y); ++y)
        for (auto x = static_cast<int64_t>(lo.x); x <= static_cast<int64_t>(hi.x); ++x)
          if (tri.may_overlap(glm::dvec2(static_cast<double>(x), static_cast<double>(y))))
            visit(static_cast<uint32_t>(t), x, y);
    }
  }

  uint32_t width_, height_;
  std::vector<TexelTriangle> triangles_;
  std::vector<size_t> offsets_;  // texel i's entries are [offsets_[i], offsets_[i+1])
  std::vector<FootprintEntry> entries_;
};

void validate(const Scene& scene, const TextureTraceRequest& r) {
  if (r.object >= scene.objects.size())
    throw internal_error("texture trace of object {}, but the scene has {} objects", r.object, scene.objects.size());
  const Object& object = scene.objects[r.object];
  if (r.width == 0 || r.height == 0 || r.width > INT_MAX || r.height > INT_MAX)
    throw internal_error("texture trace size {}x{} must be positive and fit an image", r.width, r.height)
        .for_object(object.name);
  if (r.texture_coordinates.size() != object.mesh.positions.size())
    throw internal_error("texture trace has {} texture coordinates for {} vertices", r.texture_coordinates.size(),
                         object.mesh.positions.size())
        .for_object(object.name);
  if (r.samples_per_texel < 1)
    throw internal_error("samples per texel must be at least 1, not {}", r.samples_per_texel).for_object(object.name);
  if (!r.texel_levels.empty() && r.texel_levels.size() != size_t{r.width} * r.height)
    throw internal_error("texture trace has {} texel levels for {}x{} texels", r.texel_levels.size(), r.width, r.height)
        .for_object(object.name);
  const glm::dvec2 size(r.width, r.height);
  for (const glm::vec2& c : r.texture_coordinates) {
    const glm::dvec2 texel = glm::dvec2(c) * size;
    if (!(std::abs(texel.x) < kMaxTexelCoordinate && std::abs(texel.y) < kMaxTexelCoordinate))
      throw internal_error("texture coordinate ({}, {}) is not finite or too far outside the texture", c.x, c.y)
          .for_object(object.name);
  }
}

}  // namespace

// The tracer first: building its geometry checks the meshes' indices before trace uses them.
TextureTracer::TextureTracer(const Scene& scene, const GoldRenderSettings& settings, unsigned threads)
    : scene_(scene), tracer_(std::make_unique<SurfaceTracer>(scene, settings, threads)) {}

TextureTracer::~TextureTracer() = default;

TracedTexture trace_into_texture(const Scene& scene, const TextureTraceRequest& request,
                                 const GoldRenderSettings& settings) {
  return TextureTracer(scene, settings, request.threads).trace(request);
}

TracedTexture TextureTracer::trace(const TextureTraceRequest& request) const {
  const Scene& scene = scene_;
  SurfaceTracer& tracer = *tracer_;
  validate(scene, request);
  const uint32_t width = request.width, height = request.height;
  const Object& object = scene.objects[request.object];
  const TexelFootprints footprints(object.mesh, request.texture_coordinates, width, height);

  const auto spp = static_cast<uint32_t>(request.samples_per_texel);
  const uint64_t seed = request.seed ^ kTextureSeedSalt;
  const int object_index = static_cast<int>(request.object);

  TracedTexture out;
  out.diffuse = Image(static_cast<int>(width), static_cast<int>(height));
  out.specular = Image(static_cast<int>(width), static_cast<int>(height));

  const uint32_t tiles_x = (width + kTileSize - 1) / kTileSize;
  const uint32_t tiles_y = (height + kTileSize - 1) / kTileSize;
  tracer.parallel_for(static_cast<size_t>(tiles_x) * tiles_y, [&](size_t tile) {
    const auto x0 = static_cast<uint32_t>(tile % tiles_x) * kTileSize;
    const auto y0 = static_cast<uint32_t>(tile / tiles_x) * kTileSize;
    const uint32_t x1 = std::min(width, x0 + kTileSize), y1 = std::min(height, y0 + kTileSize);
    for (uint32_t y = y0; y < y1; ++y) {
      for (uint32_t x = x0; x < x1; ++x) {
        // The same per-texel sequences as render_gold's pixels, so the estimate is as good and
        // independent of the schedule; group 0 places the subsample in the texel.
        uint32_t samples = spp;
        if (!request.texel_levels.empty()) {
          const uint32_t level = request.texel_levels[size_t{y} * width + x];
          if (level == 0xff) continue;
          samples = std::max(1u, level < 16 ? spp >> (2 * level) : 0u);
        }
        const uint64_t texel_key = hash_sample(seed, x, y, ~0u);
        uint32_t hits = 0;
        glm::dvec3 diffuse(0.0), specular(0.0);
        for (uint32_t s = 0; s < samples; ++s) {
          PathSample u(texel_key, s);
          const std::optional<std::pair<int, glm::vec2>> found = footprints.find(x, y, glm::vec2(u.first()));
          if (!found) continue;
          ++hits;
          const SurfaceRadiance r = tracer.radiance(object_index, found->first, found->second, request.eye, u);
          diffuse += glm::dvec3(r.diffuse);
          specular += glm::dvec3(r.specular);
        }
        if (hits == 0) continue;  // off the surface: RGB and alpha stay 0
        const auto coverage = static_cast<float>(static_cast<double>(hits) / samples);
        const double inv = 1.0 / static_cast<double>(hits);
        out.diffuse.at(static_cast<int>(x), static_cast<int>(y)) = glm::vec4(glm::vec3(diffuse * inv), coverage);
        out.specular.at(static_cast<int>(x), static_cast<int>(y)) = glm::vec4(glm::vec3(specular * inv), coverage);
      }
    }
  });
  return out;
}

}  // namespace rayfold
