#include "engine/infer/texel_id_capture.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstring>

#include <glm/mat4x4.hpp>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/thread_pool.h"
#include "engine/core/timing.h"
#include "engine/infer/probe_passes.h"

namespace rayfold {
namespace {

using gpu::FilterMode;

// Which texels one pass probes: a grid of spacing (sx, sy) at offset (ox, oy) on the levels
// ≡ phase (mod level_spacing). Along an axis that wraps the grid is cyclic. With a cluster of 3
// or 2, each grid point probes the texels ox, ox+1 (, ox+2) of its cell along x (those before the
// next cell's offset), as ProbeEncoding::Clustered or Paired say; otherwise one texel.
struct ProbeGrid {
  uint32_t sx, sy, ox, oy;
  uint32_t level_spacing, phase;
  bool wrap_x = false, wrap_y = false;
  uint32_t cluster = 1;

  // The probes of this pass's clusters along x: fewer in the last cluster of a cell.
  uint32_t cluster_probes() const { return std::min(cluster, sx - ox); }
  ProbeEncoding encoding() const {
    return cluster == 3 ? ProbeEncoding::Clustered : cluster == 2 ? ProbeEncoding::Paired : ProbeEncoding::Split;
  }
  // Level m's place in the level phase: 0 where this pass probes it.
  uint32_t level_phase(uint32_t m) const { return (m + level_spacing - phase) % level_spacing; }
};

// The cells of one pass, numbered level by level (the probed ones), row by row: the names the
// paired encoding gives them. Their count bounds whether a grid can be paired.
class PassCells {
 public:
  PassCells(const ProbeGrid& grid, const TexelLayout& layout) : grid_(grid), layout_(layout) {
    first_.assign(layout.levels + 1, 0);
    for (uint32_t m = 0; m < layout.levels; ++m) {
      const bool probed = grid.level_phase(m) == 0;
      columns_.push_back(probed ? points(layout.level_width(m), grid.sx, grid.ox) : 0);
      const uint32_t rows = probed ? points(layout.level_height(m), grid.sy, grid.oy) : 0;
      first_[m + 1] = first_[m] + uint64_t{columns_[m]} * rows;
    }
  }
  uint64_t count() const { return first_.back(); }
  // The name of the cell of grid point (gx, gy) on level m.
  uint32_t name(uint32_t m, uint32_t gx, uint32_t gy) const {
    return uint32_t(first_[m] + uint64_t{(gy - grid_.oy) / grid_.sy} * columns_[m] + (gx - grid_.ox) / grid_.sx);
  }
  // The column of probe j (along x) of the cell named `cell`.
  uint32_t column(uint32_t cell, uint32_t j) const {
    const auto m = uint32_t(std::upper_bound(first_.begin(), first_.end(), uint64_t{cell}) - first_.begin()) - 1;
    const uint64_t i = cell - first_[m];
    return layout_.column(m, grid_.ox + uint32_t(i % columns_[m]) * grid_.sx + j,
                          grid_.oy + uint32_t(i / columns_[m]) * grid_.sy);
  }

 private:
  // Grid points along an axis of `size` texels (one, the offset's, where the spacing exceeds it).
  static uint32_t points(uint32_t size, uint32_t spacing, uint32_t offset) {
    return offset < size ? (size - 1 - offset) / spacing + 1 : 0;
  }
  ProbeGrid grid_;
  const TexelLayout& layout_;
  std::vector<uint64_t> first_;    // per level: the name of its first cell; last: the count
  std::vector<uint32_t> columns_;  // per level: grid points along x
};

// Paired cell names stay well below 2^16, where the anisotropic filter's 1 ± ε keeps them integral.
constexpr uint64_t kPairedMaxCells = 1u << 16;

// The most probe weights one pixel reports per pass: the clustered encoding's three channels.
constexpr uint32_t kClusterProbes = 3;
// Cell identifiers in one float channel stay integral through filtering (a lerp of equal values
// is that value) and round back exactly while well below 2^24; past this the split encoding's
// two 16-bit channels are used.
constexpr uint32_t kClusteredMaxTexels = 1u << 22;

// Nearest grid coordinate to texel coordinate t on an axis of `size` texels, or -1 if the
// grid has no point on this axis. On a wrapping axis distance is taken modulo `size`: the
// spacing then divides `size` (periodic grid) or exceeds it (one point, nearest to every texel).
int nearest_grid(double t, uint32_t spacing, uint32_t offset, uint32_t size, bool wraps) {
  if (offset >= size) return -1;
  if (wraps) {
    if (size <= spacing) return static_cast<int>(offset);
    const double g = offset + spacing * std::round((t - offset) / spacing);
    const int64_t n = static_cast<int64_t>(g) % static_cast<int64_t>(size);
    return static_cast<int>(n < 0 ? n + size : n);
  }
  const double k = std::round((t - offset) / spacing);
  const double last = std::floor(double(size - 1 - offset) / spacing);
  return static_cast<int>(offset + spacing * std::clamp(k, 0.0, last));
}

// Probe spacing along an axis that repeats, at least `minimum`. The grid must tile the period of
// every level: otherwise the neighbourhood of the last probe of a level and that of its first
// meet across the wrap, closer than the spacing, and a footprint straddling the seam mixes them.
// So the smallest spacing that divides every level it does not exceed (a level no wider than the
// spacing holds a single probe, nearest to all its texels cyclically); rounding down instead
// would shrink the neighbourhoods below what the filter needs. For the power-of-two textures of
// charts this is the next power of two: 4 for bilinear, 8 for trilinear, and for anisotropic
// filtering the footprint's spacing rounded up. It never exceeds the widest level.
uint32_t wrapping_spacing(uint32_t minimum, const TexelLayout& layout, bool x_axis) {
  for (uint32_t spacing = std::max(minimum, 1u);; ++spacing) {
    bool tiles = true;
    for (uint32_t m = 0; m < layout.levels && tiles; ++m) {
      const uint32_t size = x_axis ? layout.level_width(m) : layout.level_height(m);
      tiles = size <= spacing || size % spacing == 0;
    }
    if (tiles) return spacing;
  }
}

// The probe texture of one pass, every level, in TexelLayout order, written into `texels`; the
// rows of large levels in parallel (a 1024² chain is 22 MB a pass).
void write_probe_texels(const TexelLayout& layout, const ProbeGrid& grid, std::span<glm::vec4> texels,
                        ThreadPool& pool) {
  const uint32_t probes = grid.cluster_probes();
  const ProbeEncoding encoding = grid.encoding();
  const std::optional<PassCells> cells =
      encoding == ProbeEncoding::Paired ? std::optional<PassCells>(std::in_place, grid, layout) : std::nullopt;
  // Texels are labelled by the nearest cluster's centre, so the cell holds every probe's
  // neighbourhood with the same margin a single probe has in a cell of sx − (probes − 1).
  const double centre = 0.5 * (probes - 1);
  for (uint32_t m = 0; m < layout.levels; ++m) {
    // The probed level whose neighbourhoods this level's texels belong to: itself, or the
    // adjacent probed level (trilinear mixes each probed level with one neighbour).
    int l = static_cast<int>(m);
    if (grid.level_spacing > 1) {
      const int r = static_cast<int>(grid.level_phase(m));
      if (r == 1) l = static_cast<int>(m) - 1;                                              // just above a probed level
      else if (r == static_cast<int>(grid.level_spacing) - 1) l = static_cast<int>(m) + 1;  // just below one
      else if (r != 0) l = -1;                                                              // touches no probed level
    }
    if (l < 0 || l >= static_cast<int>(layout.levels)) {
      const auto level = texels.begin() + layout.level_offset[m];
      std::fill_n(level, size_t{layout.level_width(m)} * layout.level_height(m), glm::vec4(0.0f));
      continue;
    }
    const uint32_t lw = layout.level_width(static_cast<uint32_t>(l)),
                   lh = layout.level_height(static_cast<uint32_t>(l));
    const uint32_t mw = layout.level_width(m), mh = layout.level_height(m);
    // The grid coordinate nearest each column's and each row's texel centre (in level l's
    // coordinates), once per axis rather than once per texel.
    auto nearest_per_axis = [](uint32_t n, uint32_t ln, uint32_t spacing, uint32_t offset, bool wraps, double shift) {
      std::vector<int> g(n);
      for (uint32_t i = 0; i < n; ++i)
        g[i] = nearest_grid((i + 0.5) * ln / n - 0.5 - shift, spacing, offset, ln, wraps);
      return g;
    };
    const std::vector<int> gx = nearest_per_axis(mw, lw, grid.sx, grid.ox, grid.wrap_x, centre);
    const std::vector<int> gy = nearest_per_axis(mh, lh, grid.sy, grid.oy, grid.wrap_y, 0.0);
    // Per column, the cell's place in its row of cells (paired names are row + column).
    std::vector<uint32_t> cell_x(cells ? mw : 0);
    for (size_t x = 0; x < cell_x.size(); ++x) cell_x[x] = gx[x] < 0 ? 0 : (uint32_t(gx[x]) - grid.ox) / grid.sx;
    auto write_row = [&](size_t row) {
      const uint32_t y = uint32_t(row);
      glm::vec4* out = texels.data() + layout.column(m, 0, y);
      std::fill_n(out, mw, glm::vec4(0.0f));
      if (gy[y] < 0) return;
      const uint32_t row_id = layout.column(uint32_t(l), 0, uint32_t(gy[y]));
      const uint32_t row_cell = cells ? cells->name(uint32_t(l), grid.ox, uint32_t(gy[y])) : 0;
      const bool probed_row = static_cast<int>(m) == l && static_cast<int>(y) == gy[y];
      for (uint32_t x = 0; x < mw; ++x) {
        if (gx[x] < 0) continue;
        const uint32_t id = row_id + uint32_t(gx[x]);
        const int j = static_cast<int>(x) - gx[x];
        const bool probe = probed_row && j >= 0 && j < static_cast<int>(probes);
        if (encoding == ProbeEncoding::Clustered) {
          out[x] = glm::vec4(0.0f, 0.0f, 0.0f, static_cast<float>(id));
          if (probe) out[x][j] = 1.0f;
        } else if (encoding == ProbeEncoding::Paired) {
          const uint32_t cell = row_cell + cell_x[x];
          out[x] = glm::vec4(probe && j == 0 ? 1.0f : 0.0f, static_cast<float>(cell), probe && j == 1 ? 1.0f : 0.0f,
                             static_cast<float>(check_code(cell)));
        } else {
          out[x] = glm::vec4(probe ? 1.0f : 0.0f, static_cast<float>(id & 0xFFFFu), static_cast<float>(id >> 16),
                             static_cast<float>(check_code(id)));
        }
      }
    };
    constexpr size_t kRowsInParallel = 256;  // levels below this write serially, not worth the tasks
    if (mh >= kRowsInParallel) pool.parallel_for(0, mh, write_row, 16);
    else
      for (uint32_t y = 0; y < mh; ++y) write_row(y);
  }
}

// Per texel: its own coordinates and their squares in its level's units, so a render gives each
// pixel's footprint mean and variance (the filter is linear and normalized). With `shift_x` /
// `shift_y` the coordinate starts half a level further, cyclically: a footprint straddling the
// seam of a repeating axis, whose variance the plain coordinates overstate by the whole period,
// is then measured correctly.
// Coordinates start at 1, so a pixel the object covers has a mean of at least 1 and one it does not
// cover stays 0.
std::vector<glm::vec4> moment_texels(const TexelLayout& layout, bool shift_x = false, bool shift_y = false) {
  std::vector<glm::vec4> texels(layout.texel_count());
  for (uint32_t m = 0; m < layout.levels; ++m) {
    const uint32_t w = layout.level_width(m), h = layout.level_height(m);
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        const float cx = float((shift_x ? (x + w / 2) % w : x) + 1), cy = float((shift_y ? (y + h / 2) % h : y) + 1);
        texels[layout.column(m, x, y)] = glm::vec4(cx, cx * cx, cy, cy * cy);
      }
  }
  return texels;
}

// Per texel: its level's number plus one, so a trilinear render gives each pixel m + 1 + f where
// it blends levels m and m + 1 by (1 − f, f), and 0 where the object does not cover it.
std::vector<glm::vec4> level_texels(const TexelLayout& layout) {
  std::vector<glm::vec4> texels(layout.texel_count());
  for (uint32_t m = 0; m < layout.levels; ++m)
    std::fill_n(texels.begin() + layout.level_offset[m], size_t{layout.level_width(m)} * layout.level_height(m),
                glm::vec4(float(m + 1), 0.0f, 0.0f, 0.0f));
  return texels;
}

// A spacing that is enough along a clamped axis, made cyclic along a repeating one.
uint32_t axis_spacing(uint32_t minimum, const TexelLayout& layout, bool wraps, bool x_axis) {
  return wraps ? wrapping_spacing(minimum, layout, x_axis) : minimum;
}

// The probe grid a filter needs, at offset 0 and phase 0 (the passes step through the others),
// and for anisotropic filtering the spacing each pixel's own footprint needs. That filter
// measures the footprint's spread per axis first, by rendering texel coordinates and squares;
// along a repeating axis also with the coordinates shifted half a level, keeping per pixel the
// smaller variance (only a footprint across the seam differs, and then only the shifted one is
// right). Those renders count in `renderings`; they also tell which pixels the object covers.
struct ProbePlan {
  ProbeGrid grid;                         // every pixel's, where one pass set serves them all
  bool per_pixel = false;                 // anisotropic: pass sets by each pixel's own spacing
  bool paired = false;                    // anisotropic: those sets probe two texels a pass where they can
  std::vector<glm::uvec2> pixel_spacing;  // per target pixel (anisotropic only)
  std::vector<uint8_t> covered;           // per target pixel: the object is visible there (anisotropic only)
  // Trilinear: per target pixel, a bit for each level phase whose probed levels it reads (0 where
  // the object does not cover it). A pixel reads one level or blends two adjacent ones, so it
  // needs one or two of the three phases' passes, and the others would shade it for nothing.
  std::vector<uint8_t> level_phases;
};

ProbePlan plan_probes(TexelIdCapture& capture, const Scene& scene, const Camera& camera, const CaptureRequest& request,
                      const TexelLayout& layout, bool clustered, uint32_t& renderings) {
  const bool wrap_x = request.address_u == gpu::AddressMode::Repeat,
             wrap_y = request.address_v == gpu::AddressMode::Repeat;
  auto spacing_x = [&](uint32_t s) { return axis_spacing(s, layout, wrap_x, true); };
  auto spacing_y = [&](uint32_t s) { return axis_spacing(s, layout, wrap_y, false); };
  ProbePlan plan;
  ProbeGrid& grid = plan.grid;
  switch (request.filter) {
    // A probe's neighbourhood reaches 1 texel for bilinear filtering and 2.5 for trilinear (the
    // coarser level's taps, in the probed level's texels), so cells of 3 and 6 texels; a cluster
    // of three probes along x widens its cell by 2.
    case FilterMode::Nearest:
    case FilterMode::Bilinear:
      grid = clustered ? ProbeGrid{spacing_x(5), spacing_y(3), 0, 0, 1, 0}
                       : ProbeGrid{spacing_x(3), spacing_y(3), 0, 0, 1, 0};
      break;
    case FilterMode::Trilinear: {
      grid = clustered ? ProbeGrid{spacing_x(8), spacing_y(6), 0, 0, 3, 0}
                       : ProbeGrid{spacing_x(6), spacing_y(6), 0, 0, 3, 0};
      const Image levels = capture.render_textured(scene, camera, request, level_texels(layout));
      ++renderings;
      // The levels a pixel reads, from m + 1 + f. A whole m + 1 is level m alone: a magnified
      // pixel (level 0 only, most of the walls), or a blend whose other weight rounds away in
      // the render and so lies below the float rounding A·x is held to. Any other value is
      // widened by a margin either way, so a blend near a whole level counts both of its
      // neighbours (a phase too many costs shading, one too few would lose entries).
      constexpr double kLevelMargin = 1e-3;
      plan.level_phases.assign(levels.pixel_count(), 0);
      for (size_t i = 0; i < levels.pixel_count(); ++i) {
        const double v = levels.pixels()[i].x;
        if (!(v > 0.0)) continue;
        const double top = layout.levels - 1.0;
        const bool whole = v == std::floor(v);
        const double margin = whole ? 0.0 : kLevelMargin;
        const auto lo = uint32_t(std::clamp(std::floor(v - 1.0 - margin), 0.0, top));
        const auto hi = uint32_t(std::clamp(std::ceil(v - 1.0 + margin), 0.0, top));
        for (uint32_t m = lo; m <= hi; ++m) plan.level_phases[i] |= uint8_t(1u << (m % grid.level_spacing));
      }
      break;
    }
    case FilterMode::Anisotropic: {
      const Image moments = capture.render_textured(scene, camera, request, moment_texels(layout));
      ++renderings;
      std::optional<Image> shifted;
      if (wrap_x || wrap_y) {
        shifted = capture.render_textured(scene, camera, request, moment_texels(layout, wrap_x, wrap_y));
        ++renderings;
      }
      // Neighbourhoods must be wider than the footprint's support, ±3σ and the texel it reaches into.
      auto spacing = [](double var) {
        return std::max(3u, static_cast<uint32_t>(std::ceil(6.0 * std::sqrt(std::max(0.0, var)))) + 3u);
      };
      plan.pixel_spacing.resize(moments.pixel_count());
      plan.covered.resize(moments.pixel_count());
      glm::uvec2 widest(3);
      for (size_t i = 0; i < moments.pixel_count(); ++i) {
        const glm::vec4 p = moments.pixels()[i];
        plan.covered[i] = p.x > 0.0f;
        double var_x = double(p.y) - double(p.x) * p.x, var_y = double(p.w) - double(p.z) * p.z;
        if (shifted) {
          const glm::vec4 q = shifted->pixels()[i];
          if (wrap_x) var_x = std::min(var_x, double(q.y) - double(q.x) * q.x);
          if (wrap_y) var_y = std::min(var_y, double(q.w) - double(q.z) * q.z);
        }
        plan.pixel_spacing[i] = {spacing(var_x), spacing(var_y)};
        widest = glm::max(widest, plan.pixel_spacing[i]);
      }
      plan.per_pixel = request.first_spacing == 0;
      plan.paired = plan.per_pixel && request.clustered_probes;
      if (request.first_spacing > 0) widest = glm::uvec2(request.first_spacing);
      grid = {std::min(spacing_x(widest.x), layout.width), std::min(spacing_y(widest.y), layout.height), 0, 0, 1, 0};
      break;
    }
  }
  grid.wrap_x = wrap_x;
  grid.wrap_y = wrap_y;
  if (clustered) grid.cluster = kClusterProbes;
  return plan;
}

// Every pass of a grid: each probe offset on each level phase, or on `only_phase` alone.
std::vector<ProbeGrid> passes_of(const ProbeGrid& grid, int32_t only_phase = -1) {
  std::vector<ProbeGrid> passes;
  for (uint32_t phase = 0; phase < grid.level_spacing; ++phase)
    if (only_phase < 0 || phase == uint32_t(only_phase))
      for (uint32_t oy = 0; oy < grid.sy; ++oy)
        for (uint32_t ox = 0; ox < grid.sx; ox += grid.cluster)
          passes.push_back(
              {grid.sx, grid.sy, ox, oy, grid.level_spacing, phase, grid.wrap_x, grid.wrap_y, grid.cluster});
  return passes;
}

// Pixels captured together: every pass of one probe grid over them.
struct PassSet {
  ProbeGrid grid;
  std::vector<uint32_t> pixels;  // ascending target indices
  int32_t level_phase = -1;      // the one level phase its passes probe, or −1: every one
};

// The spacing tiers of anisotropic pass sets, 3, 4, 6, 8, 12, 16, 24 …: at most 1.5× what a
// footprint needs along an axis, and few enough distinct grids that the sets stay few.
uint32_t tier_spacing(uint32_t need) {
  for (uint32_t p = 2;; p *= 2) {
    if (p >= need) return p;
    if (p + p / 2 >= need) return p + p / 2;
  }
}

// What a pass set costs, in units of one pixel of its rectangle drawn and scanned. A pass also
// writes and uploads the whole probe texture, a quarter of a pixel's cost per texel, and has a
// fixed cost (the draw's setup, the compaction's dispatch, the barriers) of ~8,000 pixels.
// Measured on lavapipe: the demo's floor (1.4 M texels) 14.5 ms a pass over one pixel; its table
// stand at 320×240 (11 k texels) 0.44 ms over 5 pixels and 1.11 ms over 16,800.
constexpr double kPassFixedPixels = 8000.0, kPassPixelsPerTexel = 0.25;

struct PixelBounds {
  uint32_t x0 = UINT32_MAX, y0 = UINT32_MAX, x1 = 0, y1 = 0;
  void add(uint32_t x, uint32_t y) {
    x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + 1), y1 = std::max(y1, y + 1);
  }
  void add(const PixelBounds& b) {
    x0 = std::min(x0, b.x0), y0 = std::min(y0, b.y0), x1 = std::max(x1, b.x1), y1 = std::max(y1, b.y1);
  }
  double area() const { return x1 > x0 ? double(x1 - x0 + 4) * double(y1 - y0 + 4) : 0.0; }
};

// The passes of a grid: each cluster offset along x, each offset along y, each level phase.
uint64_t pass_count(const ProbeGrid& grid) {
  return uint64_t{(grid.sx + grid.cluster - 1) / grid.cluster} * grid.sy * grid.level_spacing;
}

double pass_set_cost(const ProbeGrid& grid, const PixelBounds& bounds, const TexelLayout& layout) {
  const double overhead = kPassFixedPixels + kPassPixelsPerTexel * double(layout.texel_count());
  return double(pass_count(grid)) * (overhead + bounds.area());
}

// Anisotropic pass sets by each pixel's own spacing: pixels grouped by spacing tier, then a tier
// merged into a wider set wherever drawing its pixels in that set's passes costs less than passes
// of its own (by pass_set_cost). The widest footprints, a few silhouette pixels, so pay for their
// spacing alone instead of setting it for every pixel of the object. With `paired`, a tier probes
// two texels a pass (ProbeEncoding::Paired) where its cells fit the encoding's names: its spacing
// along x grows by one, since the cell, centred between the pair, must hold a footprint around
// either of them, and its passes halve.
std::vector<PassSet> pass_sets_by_spacing(std::span<const uint32_t> pixels, std::span<const glm::uvec2> need,
                                          const ProbeGrid& base, const TexelLayout& layout, uint32_t width,
                                          bool paired) {
  struct Tier {
    ProbeGrid grid;
    PixelBounds bounds;
    std::vector<uint32_t> pixels;
  };
  auto spaced_grid = [&](glm::uvec2 n, uint32_t cluster) {
    ProbeGrid grid = base;
    grid.cluster = cluster;
    grid.sx = std::min(axis_spacing(tier_spacing(n.x + cluster - 1), layout, base.wrap_x, true), layout.width);
    grid.sy = std::min(axis_spacing(tier_spacing(n.y), layout, base.wrap_y, false), layout.height);
    return grid;
  };
  auto tier_grid = [&](glm::uvec2 n) {
    if (paired) {
      const ProbeGrid grid = spaced_grid(n, 2);
      if (PassCells(grid, layout).count() < kPairedMaxCells) return grid;
    }
    return spaced_grid(n, 1);
  };
  std::vector<Tier> tiers;
  for (uint32_t p : pixels) {
    const ProbeGrid grid = tier_grid(need[p]);
    auto it = std::find_if(tiers.begin(), tiers.end(), [&](const Tier& t) {
      return t.grid.sx == grid.sx && t.grid.sy == grid.sy && t.grid.cluster == grid.cluster;
    });
    if (it == tiers.end()) it = tiers.insert(tiers.end(), Tier{grid, {}, {}});
    it->bounds.add(p % width, p / width);
    it->pixels.push_back(p);
  }
  // Widest first, each tier into the set where it adds least (or a set of its own).
  std::sort(tiers.begin(), tiers.end(), [](const Tier& a, const Tier& b) {
    const uint64_t pa = uint64_t(a.grid.sx) * a.grid.sy, pb = uint64_t(b.grid.sx) * b.grid.sy;
    return pa != pb ? pa > pb : std::tie(a.grid.sx, a.grid.sy) > std::tie(b.grid.sx, b.grid.sy);
  });
  std::vector<Tier> sets;
  for (Tier& tier : tiers) {
    double best = pass_set_cost(tier.grid, tier.bounds, layout);
    Tier* into = nullptr;
    // A merged set pairs its probes only if both did: an unpaired tier's spacing leaves a pair no margin.
    auto merge = [](const ProbeGrid& a, const ProbeGrid& b) {
      ProbeGrid merged = a;
      merged.sx = std::max(a.sx, b.sx), merged.sy = std::max(a.sy, b.sy),
      merged.cluster = std::min(a.cluster, b.cluster);
      return merged;
    };
    for (Tier& set : sets) {
      const ProbeGrid merged = merge(set.grid, tier.grid);
      PixelBounds bounds = set.bounds;
      bounds.add(tier.bounds);
      const double added = pass_set_cost(merged, bounds, layout) - pass_set_cost(set.grid, set.bounds, layout);
      if (added < best) best = added, into = &set;
    }
    if (!into) {
      sets.push_back(std::move(tier));
      continue;
    }
    into->grid = merge(into->grid, tier.grid);
    into->bounds.add(tier.bounds);
    into->pixels.insert(into->pixels.end(), tier.pixels.begin(), tier.pixels.end());
  }
  std::vector<PassSet> result;
  for (Tier& set : sets) {
    std::sort(set.pixels.begin(), set.pixels.end());
    result.push_back({set.grid, std::move(set.pixels)});
  }
  return result;
}

// The passes of `grids` (of one encoding) over the pixels selected in `passes`, their probe
// textures written on `pool`.
void run_grids(ProbePasses& passes, std::span<const ProbeGrid> grids, const TexelLayout& layout, ThreadPool& pool,
               std::vector<CaptureEntry>& found) {
  if (grids.empty()) return;
  // Paired entries name a cell of their pass and the probe in it (2·cell + probe).
  std::vector<PassCells> cells;
  if (grids[0].encoding() == ProbeEncoding::Paired)
    for (const ProbeGrid& grid : grids) cells.emplace_back(grid, layout);
  passes.run(
      grids.size(), grids[0].encoding(), grids[0].cluster_probes(),
      [&](size_t pass, std::span<glm::vec4> texels) { write_probe_texels(layout, grids[pass], texels, pool); },
      [&](size_t pass, uint32_t id) { return cells.empty() ? id : cells[pass].column(id / 2, id % 2); }, found);
}

// Every pass of each pass set over its pixels. Trilinear and bilinear filtering need one set, the
// plan's grid over the object's rectangle; anisotropic filtering groups the pixels the object covers
// by the spacing their footprints need. That measure may underestimate a footprint's support: a
// pixel where two neighbourhoods met loses what its set found and is captured again, in a round of
// sets by spacing twice its need (then four times …), over such pixels only.
std::vector<CaptureEntry> run_probe_passes(ProbePasses& passes, const ProbePlan& plan, const CaptureRequest& request,
                                           const TexelLayout& layout, CaptureStats& stats) {
  const uint32_t width = request.image_width;
  ThreadPool pool;
  std::vector<CaptureEntry> found;
  std::vector<uint32_t> pixels = passes.object_pixels();
  std::vector<glm::uvec2> need = plan.pixel_spacing;
  std::vector<PassSet> sets;
  uint32_t covered = 0;  // the pixels a pass shades unmasked, where known
  if (request.filter == FilterMode::Anisotropic) {
    std::erase_if(pixels, [&](uint32_t p) { return !plan.covered[p]; });
    if (plan.per_pixel) sets = pass_sets_by_spacing(pixels, need, plan.grid, layout, width, plan.paired);
  } else if (!plan.level_phases.empty()) {
    // Trilinear: one set per level phase, of the pixels that read its levels.
    std::erase_if(pixels, [&](uint32_t p) { return plan.level_phases[p] == 0; });
    covered = uint32_t(pixels.size());
    for (uint32_t phase = 0; phase < plan.grid.level_spacing; ++phase) {
      PassSet set{plan.grid, {}, int32_t(phase)};
      for (uint32_t p : pixels)
        if (plan.level_phases[p] & (1u << phase)) set.pixels.push_back(p);
      if (!set.pixels.empty()) sets.push_back(std::move(set));
    }
    if (sets.empty()) return {};
  }
  if (sets.empty()) sets.push_back({plan.grid, std::move(pixels)});
  // Anisotropic pixels outside the main set (the one of most pixels) are wide ones; the
  // trilinear phase sets split every pixel's passes, not its footprint.
  size_t main_set = 0;
  for (size_t i = 0; i < sets.size(); ++i)
    if (sets[i].pixels.size() > sets[main_set].pixels.size()) main_set = i;
  if (request.filter == FilterMode::Anisotropic)
    for (size_t i = 0; i < sets.size(); ++i)
      if (i != main_set) stats.wide_pixels += uint32_t(sets[i].pixels.size());

  for (uint32_t round = 0; !sets.empty(); ++round) {
    std::vector<uint32_t> again;
    for (size_t i = 0; i < sets.size(); ++i) {
      const PassSet& set = sets[i];
      const auto set_start = Clock::now();
      passes.select(set.pixels, covered);
      const size_t first_new = found.size();
      const std::vector<ProbeGrid> grids = passes_of(set.grid, set.level_phase);
      run_grids(passes, grids, layout, pool, found);
      stats.renderings += uint32_t(grids.size());
      ++stats.pass_sets;
      stats.masked_sets += passes.masked() ? 1 : 0;
      std::vector<uint32_t> conflicted = passes.conflicted();
      log::debug("capture pass set {}.{}: {} pixels{}, {} passes at {}x{}{}, {:.2f} s{}", round, i, set.pixels.size(),
                 passes.masked() ? " (their quads alone)" : "", grids.size(), set.grid.sx, set.grid.sy,
                 set.grid.cluster > 1 ? fmt::format(" by {}", set.grid.cluster) : "", seconds_since(set_start),
                 conflicted.empty() ? "" : fmt::format("; {} footprints reach past it", conflicted.size()));
      if (conflicted.empty()) continue;
      if (request.filter != FilterMode::Anisotropic)
        throw internal_error("probe neighbourhoods collided under {} filtering", gpu::to_string(request.filter));
      if (set.grid.sx >= layout.width && set.grid.sy >= layout.height)
        throw internal_error("anisotropic capture: {} pixels mix probes of one level spaced past its size",
                             conflicted.size());
      // Their rows from this set are incomplete: drop them.
      found.erase(std::remove_if(found.begin() + std::ptrdiff_t(first_new), found.end(),
                                 [&](const CaptureEntry& e) {
                                   return std::binary_search(conflicted.begin(), conflicted.end(), e.pixel);
                                 }),
                  found.end());
      if (round == 0 && i == main_set) stats.wide_pixels += uint32_t(conflicted.size());
      for (uint32_t p : conflicted) need[p] = glm::max(need[p] * 2u, glm::uvec2(set.grid.sx + 1, set.grid.sy + 1));
      again.insert(again.end(), conflicted.begin(), conflicted.end());
    }
    std::sort(again.begin(), again.end());
    sets = again.empty() ? std::vector<PassSet>{}
                         : pass_sets_by_spacing(again, need, plan.grid, layout, width, plan.paired);
  }
  stats.spacing_x = plan.grid.sx;
  stats.spacing_y = plan.grid.sy;
  stats.level_spacing = plan.grid.level_spacing;
  return found;
}

}  // namespace

TexelIdCapture::TexelIdCapture(gpu::Context& context, const Scene& scene)
    : context_(context), raster_(context, scene), compact_pipeline_(make_compact_pipeline(context)) {}

TexelLayout TexelIdCapture::layout_for(const CaptureRequest& request) const {
  if (request.texture_width == 0 || request.texture_height == 0) throw internal_error("empty texture");
  TexelLayout layout = TexelLayout::full_chain(request.texture_width, request.texture_height);
  if (request.filter == FilterMode::Bilinear || request.filter == FilterMode::Nearest) {
    // These read level 0 only, so the other levels are not unknowns.
    layout.levels = 1;
    layout.level_offset.resize(1);
  }
  return layout;
}

Image TexelIdCapture::render_textured(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                                      const std::vector<glm::vec4>& texels) {
  const TexelLayout layout = layout_for(request);
  if (texels.size() != layout.texel_count())
    throw internal_error("{} texels given, {} expected", texels.size(), layout.texel_count());
  const glm::mat4 clip_from_world =
      scene.projection_matrix(camera, float(request.image_width) / float(request.image_height)) *
      scene.view_matrix(camera);
  const gpu::GpuImage texture = gpu::upload_texture(context_, layout.width, layout.height, layout.levels, texels);
  const vk::raii::Sampler sampler = gpu::make_sampler(context_, request.filter, request.address_u, request.address_v);
  return raster_.render_textured(scene, clip_from_world, request.object, request.uv_transform, texture, sampler,
                                 request.image_width, request.image_height);
}

RenderingMatrix TexelIdCapture::capture(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                                        CaptureStats* stats) {
  const auto start = Clock::now();
  if (request.object >= scene.objects.size())
    throw internal_error("capture of object {} of {}", request.object, scene.objects.size());
  const TexelLayout layout = layout_for(request);
  const uint32_t W = request.image_width, H = request.image_height;
  const glm::mat4 clip_from_world = scene.projection_matrix(camera, float(W) / float(H)) * scene.view_matrix(camera);

  // The whole scene's depth first, so only pixels where the object is visible become rows.
  gpu::RenderTarget target(context_, W, H, {gpu::kObjectRasterFormat}, true);
  raster_.render_depth(scene, clip_from_world, target);

  // Three probes to a pass where the filter returns a constant region's value exactly (not the
  // anisotropic filter's normalized sum), the cell names fit one float channel, and the entry
  // buffer for three weights a pixel fits one storage binding. The anisotropic filter's pass sets
  // pair their probes where the buffer holds two weights a pixel.
  auto entries_fit = [&](uint32_t probes) {
    return uint64_t{W} * H * probes * sizeof(glm::uvec4) <= context_.info().max_storage_range;
  };
  const bool clustered = request.clustered_probes && request.filter != FilterMode::Anisotropic &&
                         layout.texel_count() <= kClusteredMaxTexels && entries_fit(kClusterProbes);
  CaptureStats run;
  ProbePlan plan = plan_probes(*this, scene, camera, request, layout, clustered, run.renderings);
  plan.paired = plan.paired && entries_fit(2);
  const vk::raii::Sampler sampler = gpu::make_sampler(context_, request.filter, request.address_u, request.address_v);
  const Object& object = scene.objects[request.object];
  ProbePasses passes(context_, compact_pipeline_, layout, target,
                     screen_rectangle(object.mesh, clip_from_world * scene.object_to_world(object), W, H),
                     plan.paired ? 2 : plan.grid.cluster,
                     [&](const vk::raii::CommandBuffer& cmd, const gpu::GpuImage& texture,
                         std::optional<vk::Rect2D> area) {
                       raster_.record_textured(cmd, scene, clip_from_world, request.object, request.uv_transform,
                                               texture, sampler, target, area);
                     });
  const auto passes_start = Clock::now();
  std::vector<CaptureEntry> found = run_probe_passes(passes, plan, request, layout, run);
  const double passes_seconds = seconds_since(passes_start);
  RenderingMatrix A = compact_rows(std::move(found), layout, W, H);
  run.seconds = seconds_since(start);
  log::debug(
      "capture of object {}: {} passes in {:.2f} s (probe textures {:.2f} s, device {:.2f} s, readback {:.2f} s), "
      "{:.2f} s in all",
      request.object, run.renderings, passes_seconds, passes.seconds().probes, passes.seconds().device,
      passes.seconds().readback, run.seconds);
  if (stats) *stats = run;
  return A;
}

}  // namespace rayfold
