#include "engine/infer/chart.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <tuple>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat2x2.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include "engine/core/error.h"
#include "engine/infer/min_area_rectangle.h"

namespace rayfold {
namespace {

using glm::dmat2;
using glm::dmat3;
using glm::dmat4;
using glm::dvec2;
using glm::dvec3;
using glm::dvec4;

// One visible triangle edge in one sample: its texture-space vector (the part inside the view
// frustum), its length on screen in pixels, and the screen area (pixels) of the triangle beside it.
struct EdgeObservation {
  float du, dv;
  float screen_length;
  float weight;
};

// Signed distance of a clip-space point to the six frustum planes (inside ≥ 0): Vulkan's
// -w ≤ x, y ≤ w and 0 ≤ z ≤ w.
double plane_distance(const dvec4& c, int plane) {
  switch (plane) {
    case 0: return c.w + c.x;
    case 1: return c.w - c.x;
    case 2: return c.w + c.y;
    case 3: return c.w - c.y;
    case 4: return c.z;
    default: return c.w - c.z;
  }
}
constexpr int kFrustumPlanes = 6;

// Liang-Barsky in homogeneous coordinates: the parameter range of segment a→b inside the frustum.
bool clip_segment(const dvec4& a, const dvec4& b, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  for (int p = 0; p < kFrustumPlanes; ++p) {
    const double da = plane_distance(a, p), db = plane_distance(b, p);
    if (da < 0 && db < 0) return false;
    if (da < 0) t0 = std::max(t0, da / (da - db));
    else if (db < 0) t1 = std::min(t1, da / (da - db));
  }
  return t0 < t1;
}

struct ClipVertex {
  dvec4 clip;
  dvec2 uv;
};

// Sutherland-Hodgman against the frustum: the triangle's part that can be on screen.
std::vector<ClipVertex> clip_triangle(const std::array<ClipVertex, 3>& triangle) {
  std::vector<ClipVertex> polygon(triangle.begin(), triangle.end()), next;
  for (int p = 0; p < kFrustumPlanes && !polygon.empty(); ++p) {
    next.clear();
    for (size_t i = 0; i < polygon.size(); ++i) {
      const ClipVertex& a = polygon[i];
      const ClipVertex& b = polygon[(i + 1) % polygon.size()];
      const double da = plane_distance(a.clip, p), db = plane_distance(b.clip, p);
      if (da >= 0) next.push_back(a);
      if ((da >= 0) != (db >= 0)) {
        const double t = da / (da - db);
        next.push_back({a.clip + t * (b.clip - a.clip), a.uv + t * (b.uv - a.uv)});
      }
    }
    std::swap(polygon, next);
  }
  return polygon;
}

bool inside_frustum(const dvec4& c) {
  for (int p = 0; p < kFrustumPlanes; ++p)
    if (plane_distance(c, p) < 0) return false;
  return true;
}

// A triangle without texture area (to 1e-6 of its longest edge squared) cannot be sampled at any
// scale, so it is left out of the stretch bound rather than blowing the texture up.
bool degenerate_uv(const Mesh& mesh, size_t triangle) {
  const dvec2 a(mesh.uvs[mesh.indices[3 * triangle]]), b(mesh.uvs[mesh.indices[3 * triangle + 1]]),
      c(mesh.uvs[mesh.indices[3 * triangle + 2]]);
  const dvec2 e1 = b - a, e2 = c - a, e3 = c - b;
  const double area2 = std::abs(e1.x * e2.y - e1.y * e2.x);
  const double longest2 = std::max({glm::dot(e1, e1), glm::dot(e2, e2), glm::dot(e3, e3)});
  return !(area2 > 1e-6 * longest2);
}

// Largest eigenvalue of the symmetric [[a, b], [b, c]] and its unit eigenvector.
std::pair<double, dvec2> top_eigen(double a, double b, double c) {
  const double mean = 0.5 * (a + c), half = 0.5 * (a - c);
  const double lambda = mean + std::sqrt(half * half + b * b);
  dvec2 v = std::abs(b) > 1e-300 ? dvec2(lambda - c, b) : (a >= c ? dvec2(1, 0) : dvec2(0, 1));
  const double length = glm::length(v);
  v = length > 0 ? v / length : dvec2(1, 0);
  return {lambda, v};
}

// Largest squared singular value over the pixels of chart→screen for the linear chart `texels_from_uv`,
// given each pixel's uv-space metric P = (∂pixel/∂uv)ᵀ(∂pixel/∂uv); and the pixel's index.
std::pair<double, size_t> max_stretch_squared(const dmat2& texels_from_uv, std::span<const glm::vec3> metrics) {
  const dmat2 B = glm::inverse(texels_from_uv);
  double worst = 0.0;
  size_t at = 0;
  for (size_t i = 0; i < metrics.size(); ++i) {
    const glm::vec3& m = metrics[i];
    const dmat2 P(m.x, m.y, m.y, m.z);
    const dmat2 K = glm::transpose(B) * P * B;
    const double mean = 0.5 * (K[0][0] + K[1][1]), half = 0.5 * (K[0][0] - K[1][1]);
    const double lambda = mean + std::sqrt(half * half + K[0][1] * K[0][1]);
    if (lambda > worst) {
      worst = lambda;
      at = i;
    }
  }
  return {worst, at};
}

// The symmetric positive square root of the 2×2 metric [[a, b], [b, c]].
dmat2 metric_root(const dvec3& q) {
  const double det = q.x * q.z - q.y * q.y;
  const double s = std::sqrt(std::max(det, 0.0)), t = std::sqrt(q.x + q.z + 2 * s);
  return dmat2(q.x + s, q.y, q.y, q.z + s) / t;
}

bool positive_definite(const dvec3& q) { return q.x > 0 && q.z > 0 && q.x * q.z - q.y * q.y > 0; }

// Equation 3.1: Σ w (|A·Δuv| − s)² / min(|A·Δuv|, s)², which only depends on the metric
// AᵀA = [[a, b], [b, c]] (rotation is fixed later by the bounding rectangle), so it is fitted
// as (a, b, c): a linear least-squares start on |A·Δuv|² ≈ s², then Levenberg-Marquardt steps.
// `diagonal` fixes b = 0, the scale-only map a wrapping dimension allows.
dmat2 most_isometric_map(std::span<const EdgeObservation> edges, bool diagonal, int iterations) {
  struct Edge {
    dvec3 f;  // (du², 2 du dv, dv²): |A·Δuv|² = f·q
    double s, w;
  };
  std::vector<Edge> usable;
  usable.reserve(edges.size());
  for (const EdgeObservation& e : edges) {
    const double du = e.du, dv = e.dv;
    if (!(e.screen_length > 1e-6f) || !(e.weight > 0) || !(du * du + dv * dv > 1e-24)) continue;
    usable.push_back({dvec3(du * du, 2 * du * dv, dv * dv), double(e.screen_length), double(e.weight)});
  }
  if (usable.empty()) return dmat2(1.0);

  auto solve = [&](dmat3 N, dvec3 r) -> std::optional<dvec3> {
    if (diagonal) {
      N[0][1] = N[1][0] = N[2][1] = N[1][2] = 0;
      N[1][1] = 1;
      r.y = 0;
    }
    const double scale = std::max({std::abs(N[0][0]), std::abs(N[1][1]), std::abs(N[2][2]), 1e-300});
    if (!(std::abs(glm::determinant(N / scale)) > 1e-18)) return std::nullopt;
    const dvec3 x = glm::inverse(N) * r;
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) return std::nullopt;
    return x;
  };

  // Start: Σ (w / s⁴)(f·q − s²)², relative errors so short and long edges count alike.
  dmat3 N(0.0);
  dvec3 r(0.0);
  for (const Edge& e : usable) {
    const double wt = e.w / (e.s * e.s * e.s * e.s);
    N += wt * glm::outerProduct(e.f, e.f);
    r += wt * e.s * e.s * e.f;
  }
  dvec3 q(0.0);
  if (const auto start = solve(N, r); start && positive_definite(*start)) q = *start;
  else {
    // An isotropic scale: the weighted mean of screen length per texture length.
    double sum = 0, weight = 0;
    for (const Edge& e : usable) {
      sum += e.w * e.s / std::sqrt(e.f.x + e.f.z);
      weight += e.w;
    }
    const double k = sum / weight;
    q = dvec3(k * k, 0, k * k);
  }

  auto residual = [](const Edge& e, const dvec3& q, double* slope) {
    const double L = std::sqrt(std::max(glm::dot(e.f, q), 1e-300));
    const double root_w = std::sqrt(e.w);
    // Divided by the shorter of the two lengths: an edge k times too long and one k times too
    // short cost the same.
    if (L >= e.s) {
      if (slope) *slope = root_w / e.s / (2 * L);
      return root_w * (L / e.s - 1);
    }
    if (slope) *slope = root_w * e.s / (L * L) / (2 * L);
    return root_w * (1 - e.s / L);
  };
  auto cost = [&](const dvec3& q) {
    double c = 0;
    for (const Edge& e : usable) {
      const double r = residual(e, q, nullptr);
      c += r * r;
    }
    return c;
  };

  double current = cost(q), damping = 1e-3;
  for (int it = 0; it < iterations; ++it) {
    dmat3 JtJ(0.0);
    dvec3 Jtr(0.0);
    for (const Edge& e : usable) {
      double slope = 0;
      const double res = residual(e, q, &slope);
      const dvec3 g = slope * e.f;  // ∂residual/∂q
      JtJ += glm::outerProduct(g, g);
      Jtr += res * g;
    }
    double gain = 0;
    for (int attempt = 0; attempt < 12; ++attempt) {
      dmat3 H = JtJ;
      for (int k = 0; k < 3; ++k) H[k][k] *= 1 + damping;
      if (const auto step = solve(H, -Jtr)) {
        const dvec3 candidate = q + *step;
        const double c = positive_definite(candidate) ? cost(candidate) : INFINITY;
        if (c < current) {
          gain = current - c;
          q = candidate;
          current = c;
          damping = std::max(damping / 3, 1e-9);
          break;
        }
      }
      damping *= 4;
    }
    if (!(gain > 1e-12 * current)) break;
  }
  if (diagonal) q.y = 0;
  return metric_root(q);
}

// Step 4: scale the chart along its direction of largest stretch until no covered pixel sees a
// texel longer than `bound` pixels; a diagonal (wrapping) chart scales only along its axes.
dmat2 bound_stretch(dmat2 A, std::span<const glm::vec3> metrics, double bound, bool diagonal) {
  if (metrics.empty()) return A;
  for (int it = 0; it < 100; ++it) {
    const auto [worst, at] = max_stretch_squared(A, metrics);
    const double sigma = std::sqrt(worst);
    if (!(sigma > bound)) return A;
    const glm::vec3& m = metrics[at];
    const dmat2 B = glm::inverse(A);
    const dmat2 K = glm::transpose(B) * dmat2(m.x, m.y, m.y, m.z) * B;
    const dvec2 v = top_eigen(K[0][0], K[0][1], K[1][1]).second;  // texel-space direction
    const dmat2 stretch = diagonal ? dmat2(1 + (sigma - 1) * v.x * v.x, 0, 0, 1 + (sigma - 1) * v.y * v.y)
                                   : dmat2(1.0) + (sigma - 1) * glm::outerProduct(v, v);
    A = stretch * A;
  }
  // Directional steps that did not converge end in one uniform scale, which always meets the bound.
  const double sigma = std::sqrt(max_stretch_squared(A, metrics).first);
  if (sigma > bound) A *= sigma / bound * (1 + 1e-9);
  return A;
}

uint32_t next_power_of_two(double texels) {
  const double clamped = std::clamp(std::ceil(texels - 1e-9), 1.0, double(1u << 31));
  return std::bit_ceil(static_cast<uint32_t>(clamped));
}

}  // namespace

TextureWrap detect_texture_wrap(const Mesh& mesh) {
  if (mesh.positions.empty() || mesh.uvs.size() != mesh.positions.size()) return {};
  glm::dvec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, glm::dvec3(p));
    hi = glm::max(hi, glm::dvec3(p));
  }
  const double cell = 1e-6 * std::max(glm::length(hi - lo), 1e-30);
  using Key = std::tuple<int64_t, int64_t, int64_t, uint32_t>;
  std::vector<Key> keys(mesh.positions.size());
  for (size_t i = 0; i < keys.size(); ++i) {
    const glm::dvec3 q = (glm::dvec3(mesh.positions[i]) - lo) / cell;
    keys[i] = {std::llround(q.x), std::llround(q.y), std::llround(q.z), uint32_t(i)};
  }
  std::sort(keys.begin(), keys.end());
  size_t u_pairs = 0, v_pairs = 0;
  for (size_t begin = 0; begin < keys.size();) {
    size_t end = begin + 1;
    auto same_place = [](const Key& a, const Key& b) {
      return std::get<0>(a) == std::get<0>(b) && std::get<1>(a) == std::get<1>(b) && std::get<2>(a) == std::get<2>(b);
    };
    while (end < keys.size() && same_place(keys[begin], keys[end])) ++end;
    // A pole can gather many copies; a few dozen decide the question.
    const size_t last = std::min(end, begin + 64);
    for (size_t i = begin; i < last; ++i)
      for (size_t j = i + 1; j < last; ++j) {
        const glm::vec2 a = mesh.uvs[std::get<3>(keys[i])], b = mesh.uvs[std::get<3>(keys[j])];
        const double du = std::abs(double(a.x) - b.x), dv = std::abs(double(a.y) - b.y);
        if (std::abs(du - 1) < 1e-4 && dv < 1e-4) ++u_pairs;
        if (std::abs(dv - 1) < 1e-4 && du < 1e-4) ++v_pairs;
      }
    begin = end;
  }
  return {.u = u_pairs >= 2, .v = v_pairs >= 2};
}

std::optional<double> branch_cut_position(std::vector<glm::dvec2> intervals, double start, double min_gap) {
  if (intervals.empty()) return std::nullopt;
  std::sort(intervals.begin(), intervals.end(), [](glm::dvec2 a, glm::dvec2 b) { return a.x < b.x; });
  std::vector<glm::dvec2> merged;
  for (const glm::dvec2& i : intervals) {
    if (!merged.empty() && i.x <= merged.back().y) merged.back().y = std::max(merged.back().y, i.y);
    else merged.push_back(i);
  }
  // The gap across the seam first, so a tie keeps the seam where it is.
  double best_gap = (start + 1 - merged.back().y) + (merged.front().x - start);
  double best = start;
  for (size_t i = 0; i + 1 < merged.size(); ++i) {
    const double gap = merged[i + 1].x - merged[i].y;
    if (gap > best_gap) {
      best_gap = gap;
      best = 0.5 * (merged[i].y + merged[i + 1].x);
    }
  }
  if (!(best_gap > min_gap)) return std::nullopt;
  return best;
}

// What the block's samples showed of one object.
struct ChartBuilder::Observations {
  std::vector<uint32_t> pixels;           // per triangle: covered pixels summed over the samples
  std::vector<uint8_t> seen_whole;        // per triangle: wholly inside the frustum in a sample that saw it
  std::vector<glm::vec2> clipped_points;  // uv of the on-screen parts of visible triangles cut by the frustum
  std::vector<EdgeObservation> edges;
  // Per covered pixel centre (degenerate triangles left out): the uv-space metric
  // P = (∂pixel/∂uv)ᵀ(∂pixel/∂uv) as (P00, P01, P11); for a chart c = A·uv the texel→pixel
  // Jacobian J = (∂pixel/∂uv)·A⁻¹ has JᵀJ = A⁻ᵀ·P·A⁻¹.
  std::vector<glm::vec3> metrics;
  size_t covered_pixels = 0;

  explicit Observations(size_t triangles) : pixels(triangles, 0), seen_whole(triangles, 0) {}
};

ChartBuilder::ChartBuilder(gpu::Context& context, const Scene& base_scene, uint32_t image_width, uint32_t image_height)
    : scene_(base_scene),
      image_width_(image_width),
      image_height_(image_height),
      raster_(context, base_scene),
      objects_(base_scene.objects.size()) {
  if (image_width == 0 || image_height == 0) throw internal_error("chart image size {}x{}", image_width, image_height);
  for (const Object& object : base_scene.objects)
    if (object.mesh.uvs.size() != object.mesh.positions.size())
      throw bad_input("object has no texture coordinates to chart").for_object(object.name);
}

ChartBuilder::~ChartBuilder() = default;

void ChartBuilder::clear() {
  samples_ = 0;
  for (auto& o : objects_) o.reset();
}

void ChartBuilder::add_sample(const Scene& posed, const Camera& camera) {
  const uint32_t W = image_width_, H = image_height_;
  const TriangleIdImage image = raster_.render(posed, camera, W, H);
  const TriangleNumbering& numbering = raster_.numbering();
  const dmat4 clip_from_world =
      dmat4(posed.projection_matrix(camera, float(W) / float(H))) * dmat4(posed.view_matrix(camera));

  // The triangles this sample sees, each set up once: clip-space corners and the inverse of the
  // homogeneous corner matrix, whose product with (X, Y, 1) gives perspective-correct
  // barycentrics at any pixel (and stays valid for corners behind the eye).
  struct Seen {
    size_t object;
    uint32_t primitive;
    uint32_t pixels = 0;
    std::array<ClipVertex, 3> corners;
    dmat3 inverse{0.0};
    bool measurable = false;  // contributes stretch metrics
  };
  std::vector<Seen> seen;
  std::vector<uint32_t> slot_of(numbering.first.back(), UINT32_MAX);
  std::vector<dmat4> clip_from_object(posed.objects.size());
  for (size_t i = 0; i < posed.objects.size(); ++i)
    clip_from_object[i] = clip_from_world * dmat4(posed.object_to_world(posed.objects[i]));

  for (uint32_t py = 0; py < H; ++py)
    for (uint32_t px = 0; px < W; ++px) {
      const uint32_t id = image.ids[size_t{py} * W + px];
      if (id == 0) continue;
      uint32_t& slot = slot_of[id - 1];
      if (slot == UINT32_MAX) {
        slot = static_cast<uint32_t>(seen.size());
        Seen s;
        s.object = numbering.object_of(id);
        s.primitive = numbering.primitive_of(id, s.object);
        const Mesh& mesh = scene_.objects[s.object].mesh;
        dmat3 corners(0.0);  // columns (x, y, w) of each corner
        for (int k = 0; k < 3; ++k) {
          const uint32_t v = mesh.indices[3 * size_t{s.primitive} + k];
          s.corners[k] = {clip_from_object[s.object] * dvec4(glm::dvec3(mesh.positions[v]), 1.0), dvec2(mesh.uvs[v])};
          corners[k] = dvec3(s.corners[k].clip.x, s.corners[k].clip.y, s.corners[k].clip.w);
        }
        double scale = 0;
        for (int k = 0; k < 3; ++k)
          scale = std::max({scale, std::abs(corners[k].x), std::abs(corners[k].y), std::abs(corners[k].z)});
        const double det = glm::determinant(corners);
        if (std::abs(det) > 1e-14 * scale * scale * scale && !degenerate_uv(mesh, s.primitive)) {
          s.inverse = glm::inverse(corners);
          s.measurable = true;
        }
        seen.push_back(s);
      }
      Seen& s = seen[slot];
      ++s.pixels;
      if (!s.measurable) continue;
      // ∂uv/∂pixel at the pixel centre from b = e / Σe, e = inverse·(X, Y, 1).
      const double X = (px + 0.5) * 2.0 / W - 1.0, Y = (py + 0.5) * 2.0 / H - 1.0;
      const dvec3 e = s.inverse * dvec3(X, Y, 1.0);
      const double sum = e.x + e.y + e.z;
      if (!(std::abs(sum) > 1e-300)) continue;
      const dvec3 b = e / sum;
      const dvec3 ex = s.inverse[0], ey = s.inverse[1];
      const dvec3 db_dx = (ex - b * (ex.x + ex.y + ex.z)) / sum * (2.0 / W);
      const dvec3 db_dy = (ey - b * (ey.x + ey.y + ey.z)) / sum * (2.0 / H);
      const dvec2 e1 = s.corners[1].uv - s.corners[0].uv, e2 = s.corners[2].uv - s.corners[0].uv;
      const dmat2 G(db_dx.y * e1 + db_dx.z * e2, db_dy.y * e1 + db_dy.z * e2);  // columns ∂uv/∂px, ∂uv/∂py
      const dmat2 GGt = G * glm::transpose(G);
      const double det = glm::determinant(GGt);
      if (!(det > 0) || !std::isfinite(det)) continue;
      const dmat2 P = glm::inverse(GGt);  // (∂pixel/∂uv)ᵀ(∂pixel/∂uv) = (G·Gᵀ)⁻¹
      auto& o = objects_[s.object];
      if (!o) o = std::make_unique<Observations>(scene_.objects[s.object].mesh.triangle_count());
      o->metrics.emplace_back(float(P[0][0]), float(P[0][1]), float(P[1][1]));
    }

  auto to_pixels = [&](const dvec4& c) { return dvec2((c.x / c.w + 1) * 0.5 * W, (c.y / c.w + 1) * 0.5 * H); };
  for (const Seen& s : seen) {
    auto& o = objects_[s.object];
    if (!o) o = std::make_unique<Observations>(scene_.objects[s.object].mesh.triangle_count());
    o->pixels[s.primitive] += s.pixels;
    o->covered_pixels += s.pixels;
    const bool whole =
        inside_frustum(s.corners[0].clip) && inside_frustum(s.corners[1].clip) && inside_frustum(s.corners[2].clip);
    const std::vector<ClipVertex> part = whole ? std::vector<ClipVertex>{} : clip_triangle(s.corners);
    // A triangle that covers pixels but clips to nothing (rounding) counts whole, to be safe.
    if (whole || part.empty()) o->seen_whole[s.primitive] = 1;
    for (const ClipVertex& v : part) o->clipped_points.emplace_back(v.uv);
    // Edges clipped to the frustum, weighted by this triangle's screen area: an edge between two
    // visible triangles is seen twice, which sums the areas on both sides as equation 3.1 asks.
    for (int k = 0; k < 3; ++k) {
      const ClipVertex& a = s.corners[k];
      const ClipVertex& b = s.corners[(k + 1) % 3];
      double t0 = 0, t1 = 1;
      if (!clip_segment(a.clip, b.clip, t0, t1)) continue;
      const dvec2 p0 = to_pixels(a.clip + t0 * (b.clip - a.clip)), p1 = to_pixels(a.clip + t1 * (b.clip - a.clip));
      const dvec2 duv = (t1 - t0) * (b.uv - a.uv);
      o->edges.push_back({float(duv.x), float(duv.y), float(glm::length(p1 - p0)), float(s.pixels)});
    }
  }
  ++samples_;
}

Chart ChartBuilder::chart(size_t object, const ChartSettings& settings) const {
  if (object >= objects_.size()) throw internal_error("chart of object {} of {}", object, objects_.size());
  Chart chart;
  const Observations* o = objects_[object].get();
  if (!o || o->covered_pixels == 0) return chart;
  const Mesh& mesh = scene_.objects[object].mesh;
  const size_t triangles = mesh.triangle_count();
  auto uv_of = [&](size_t t, int k) { return mesh.uvs[mesh.indices[3 * t + k]]; };
  for (size_t t = 0; t < triangles; ++t)
    if (o->pixels[t] > 0) {
      ++chart.visible_triangles;
      if (degenerate_uv(mesh, t)) ++chart.degenerate_triangles;
    }
  chart.covered_pixels = o->covered_pixels;

  // Step 2: the branch cut of each wrapping dimension, from the visible triangles' whole extents
  // (a triangle only partly on screen must not straddle the cut either).
  const TextureWrap detected = detect_texture_wrap(mesh);
  const bool wrap[2] = {settings.wrap_u.value_or(detected.u), settings.wrap_v.value_or(detected.v)};
  for (int d = 0; d < 2; ++d) {
    if (!wrap[d]) continue;
    double start = INFINITY;
    for (const glm::vec2& uv : mesh.uvs) start = std::min(start, double(uv[d]));
    std::vector<glm::dvec2> intervals;
    for (size_t t = 0; t < triangles; ++t)
      if (o->pixels[t] > 0) {
        const double a = uv_of(t, 0)[d], b = uv_of(t, 1)[d], c = uv_of(t, 2)[d];
        intervals.emplace_back(std::min({a, b, c}), std::max({a, b, c}));
      }
    const std::optional<double> cut = branch_cut_position(std::move(intervals), start, 1e-5);
    if (cut) {
      (d == 0 ? chart.mapping.cut_u : chart.mapping.cut_v) = true;
      chart.mapping.cut[d] = float(*cut);
    } else {
      (d == 0 ? chart.mapping.wraps_u : chart.mapping.wraps_v) = true;
    }
  }
  const bool diagonal = chart.mapping.wraps_u || chart.mapping.wraps_v;

  // Steps 3 and 4, in texels per unit of uv.
  dmat2 A = most_isometric_map(o->edges, diagonal, settings.isometry_iterations);
  A = bound_stretch(A, o->metrics, settings.max_singular_value, diagonal);

  // Step 5: the visible texture (after the cut), turned onto its minimum-area rectangle.
  std::vector<dvec2> points;
  for (size_t t = 0; t < triangles; ++t)
    if (o->pixels[t] > 0 && o->seen_whole[t])
      for (int k = 0; k < 3; ++k) points.push_back(A * dvec2(chart.mapping.cut_uv(uv_of(t, k))));
  for (const glm::vec2& uv : o->clipped_points) points.push_back(A * dvec2(chart.mapping.cut_uv(uv)));
  const double angle = diagonal ? 0.0 : min_area_rectangle(points).angle;
  const dmat2 R(std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle));  // rotation by −angle
  dvec2 lo(INFINITY), hi(-INFINITY);
  for (const dvec2& p : points) {
    lo = glm::min(lo, R * p);
    hi = glm::max(hi, R * p);
  }
  if (points.empty()) lo = hi = dvec2(0);
  const dmat2 texels = R * A;  // texels per uv, axis-aligned with the rectangle

  // Step 6: resolution. A wrapping axis keeps its whole period as a power of two of texels; any
  // other holds the rectangle plus margins. Reduction and the size limit scale both alike.
  const bool wraps[2] = {chart.mapping.wraps_u, chart.mapping.wraps_v};
  const double margin = settings.margin_texels;
  const double limit = double(std::bit_floor(std::max(settings.max_texture_size, 1u)));
  struct Resolution {
    double scale;
    uint32_t size[2], used[2];
  };
  auto resolution = [&](uint32_t reduction_exponent) {
    Resolution r{std::ldexp(1.0, -int(reduction_exponent)), {}, {}};
    for (int d = 0; d < 2; ++d) {
      const double extent = wraps[d] ? texels[d][d] : hi[d] - lo[d];  // texels[d][d]: axis scale when diagonal
      const double room = wraps[d] ? limit : limit - 2 * margin;
      if (extent * r.scale > room) r.scale = room / extent;
    }
    for (int d = 0; d < 2; ++d) {
      if (wraps[d]) {
        r.size[d] = r.used[d] = std::min<uint32_t>(next_power_of_two(texels[d][d] * r.scale), uint32_t(limit));
      } else {
        r.used[d] =
            static_cast<uint32_t>(std::clamp(std::ceil((hi[d] - lo[d]) * r.scale + 2 * margin - 1e-9), 1.0, limit));
        r.size[d] = std::min<uint32_t>(std::bit_ceil(r.used[d]), uint32_t(limit));
      }
    }
    return r;
  };
  // The texel cap halves the resolution until the used texels are at most max_texels_per_pixel
  // times the pixels a sample covers; only this step depends on the reduction, so the halvings
  // cost nothing beside the fit above.
  chart.reduction_exponent = settings.reduction_exponent;
  Resolution r = resolution(chart.reduction_exponent);
  const double pixels = samples_ ? double(chart.covered_pixels) / double(samples_) : 0.0;
  while (settings.max_texels_per_pixel > 0 && pixels > 0 &&
         double(r.used[0]) * r.used[1] > settings.max_texels_per_pixel * pixels && r.size[0] > 1 && r.size[1] > 1 &&
         chart.reduction_exponent < kMaxReductionExponent)
    r = resolution(++chart.reduction_exponent);
  chart.width = r.size[0];
  chart.height = r.size[1];
  chart.used_width = r.used[0];
  chart.used_height = r.used[1];

  // Normalized coordinates: row d of (scale·texels·uv − scale·lo + margin) / size, or u itself
  // along a wrapping axis, whose texture period is exactly one period of u.
  dmat2 final_texels(0.0);  // texels per uv at the final resolution, for the stretch report
  for (int d = 0; d < 2; ++d) {
    double row[3];
    if (wraps[d]) {
      row[0] = d == 0 ? 1 : 0;
      row[1] = d == 0 ? 0 : 1;
      row[2] = 0;
    } else {
      // glm is column-major: texels[column][row].
      row[0] = r.scale * texels[0][d] / r.size[d];
      row[1] = r.scale * texels[1][d] / r.size[d];
      row[2] = (margin - r.scale * lo[d]) / r.size[d];
    }
    chart.mapping.uv_to_texture[0][d] = float(row[0]);
    chart.mapping.uv_to_texture[1][d] = float(row[1]);
    chart.mapping.uv_to_texture[2][d] = float(row[2]);
    final_texels[0][d] = row[0] * r.size[d];
    final_texels[1][d] = row[1] * r.size[d];
  }
  chart.max_singular_value = o->metrics.empty() ? 0.0 : std::sqrt(max_stretch_squared(final_texels, o->metrics).first);
  return chart;
}

Chart compute_chart(gpu::Context& context, const Scene& base_scene, size_t object, std::span<const Scene> posed_block,
                    const Camera& camera, uint32_t image_width, uint32_t image_height, const ChartSettings& settings) {
  ChartBuilder builder(context, base_scene, image_width, image_height);
  for (const Scene& posed : posed_block) builder.add_sample(posed, camera);
  return builder.chart(object, settings);
}

}  // namespace rayfold
