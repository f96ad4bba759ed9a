#include "engine/infer/environment_inference.h"

#include <algorithm>
#include <span>

#include <glm/common.hpp>

#include "engine/core/error.h"
#include "engine/core/timing.h"
#include "engine/image/pixel_filter.h"
#include "engine/infer/display_filter.h"
#include "engine/infer/environment_capture.h"
#include "engine/infer/least_squares.h"
#include "engine/infer/visibility.h"

namespace rayfold {
namespace {

std::vector<glm::vec3> world_positions(const Scene& scene, const Object& object) {
  const glm::mat4 m = scene.object_to_world(object);
  std::vector<glm::vec3> out;
  out.reserve(object.mesh.positions.size());
  for (const glm::vec3& p : object.mesh.positions) out.emplace_back(m * glm::vec4(p, 1.0f));
  return out;
}

// Maps are signed: no range penalty, no clamp. A highlight of a few hundred (a lamp seen in the
// mirror) rings in the least-squares fit, and its negative lobes are what keep the pixels beside
// it dark; on the demo's vase, clamping the texels at 0 as textures are, or the range penalty's
// passes, left the distant map's own rows at 17-24 dB where the signed fit reaches 37-68 dB. The
// player clamps the colour it draws instead.
SolveSettings settings_for(float tolerance, float pyramid_weight) {
  SolveSettings s;
  s.tolerance = tolerance;
  s.pyramid_weight = pyramid_weight;
  s.range = false;
  return s;
}

MapFit fit_of(std::span<const glm::vec3> predicted, std::span<const glm::vec3> target) {
  MapFit fit;
  for (size_t r = 0; r < predicted.size(); ++r) {
    const glm::dvec3 d = glm::dvec3(predicted[r]) - glm::dvec3(target[r]);
    fit.squared_error += glm::dot(d, d);
  }
  fit.values = 3.0 * double(predicted.size());
  return fit;
}

}  // namespace

ReflectorImpostors fit_reflector_impostors(const Scene& posed, size_t object, std::span<const int> near) {
  if (object >= posed.objects.size())
    throw internal_error("impostors of object {} of {}", object, posed.objects.size());
  const Object& reflector = posed.objects[object];
  std::vector<glm::vec3> own = world_positions(posed, reflector);
  const glm::vec3 origin = area_weighted_centroid(own, reflector.mesh.indices);
  for (int n : near) {
    if (n < 0 || size_t(n) >= posed.objects.size())
      throw internal_error("near object {} of {}", n, posed.objects.size());
    const std::vector<glm::vec3> p = world_positions(posed, posed.objects[size_t(n)]);
    own.insert(own.end(), p.begin(), p.end());
  }
  std::vector<glm::vec3> all;
  for (const Object& o : posed.objects) {
    const std::vector<glm::vec3> p = world_positions(posed, o);
    all.insert(all.end(), p.begin(), p.end());
  }
  ReflectorImpostors impostors{fit_ellipsoid(own, origin), fit_box(all, origin)};
  impostors.local.origin = origin;
  return impostors;
}

EnvironmentInference::EnvironmentInference(gpu::Context& context, const Scene& scene, uint32_t width, uint32_t height,
                                           const EnvironmentInferenceSettings& settings)
    : context_(context),
      capture_(std::make_unique<EnvironmentCapture>(context, scene)),
      triangle_ids_(std::make_unique<TriangleIdRaster>(context, scene)),
      width_(width),
      height_(height),
      settings_(settings) {}

EnvironmentInference::~EnvironmentInference() = default;

std::optional<ReflectorMaps> EnvironmentInference::infer(size_t object, const Scene& posed, const Camera& camera,
                                                         const ReflectorGold& gold, const ReflectorImpostors& impostors,
                                                         bool split_hull, const ReflectorMaps* warm) {
  for (const Image* image : {&gold.coverage, &gold.specular, &gold.fresnel, &gold.distant})
    if (image->width() != int(width_) || image->height() != int(height_))
      throw internal_error("reflector gold of {}x{} for a {}x{} display grid", image->width(), image->height(), width_,
                           height_);
  const bool has_local = !gold.local.empty();
  const uint32_t s = uint32_t(std::max(1, settings_.supersampling));
  const float threshold = settings_.coverage_threshold;
  std::vector<bool> constrains(size_t{width_} * height_, false);
  for (size_t p = 0; p < constrains.size(); ++p) constrains[p] = gold.coverage.pixels()[p].x >= threshold;
  const DisplayFilterSettings display{.supersampling = int(s), .coverage_threshold = threshold};

  ReflectorMaps maps;
  auto observe = [&](const Impostor& impostor, uint32_t face_size) {
    const auto start = Clock::now();
    EnvironmentCaptureRequest request;
    request.object = object;
    request.face_size = face_size;
    request.impostor = impostor;
    request.lod_bias = settings_.lod_bias;
    request.image_width = width_ * s;
    request.image_height = height_ * s;
    EnvironmentCaptureStats stats;
    const RenderingMatrix supersampled = capture_->capture(posed, camera, request, &stats);
    maps.renderings += stats.renderings;
    RenderingMatrix a = keep_rows(filter_to_display(supersampled, PixelFilter(), display), constrains);
    maps.capture_seconds += seconds_since(start);
    return a;
  };
  auto solve = [&](const RenderingMatrix& a, std::span<const glm::vec3> b, std::span<const glm::vec3> initial) {
    const auto start = Clock::now();
    SolveResult result =
        solve_textures(context_, a, b, settings_for(settings_.tolerance, settings_.pyramid_weight), initial);
    maps.cg_iterations += result.iterations;
    maps.solve_seconds += seconds_since(start);
    return std::move(result.texels);
  };

  const RenderingMatrix distant = observe(impostors.distant, settings_.distant_face_size);
  if (distant.rows() == 0) return std::nullopt;
  maps.rows = uint32_t(distant.rows());
  maps.distant_layout = distant.texels;
  const std::vector<glm::vec3> distant_target =
      row_values(distant, segment_layer(gold.distant, gold.coverage, threshold));
  const bool warm_distant = warm && warm->distant.size() == distant.texels.texel_count();
  maps.distant = solve(distant, distant_target, warm_distant ? std::span(warm->distant) : std::span<const glm::vec3>());
  const std::vector<glm::vec3> distant_seen = distant.multiply(maps.distant);
  maps.distant_fit = fit_of(distant_seen, distant_target);
  // The local layer over the same rows, but for those on the hull when it is split off:
  // premultiplied RGB, and its coverage as a channel of its own.
  std::vector<glm::vec3> local_seen(distant.rows(), glm::vec3(0.0f));
  std::vector<float> local_alpha(distant.rows(), 0.0f);
  std::vector<bool> local_row(distant.rows(), true);  // per distant row: the local map draws there
  if (has_local && split_hull) {
    const Object& reflector = posed.objects[object];
    const std::vector<uint8_t> hull = convex_hull_triangles(reflector.mesh.positions, reflector.mesh.indices);
    const TriangleIdImage ids = triangle_ids_->render(posed, camera, width_ * s, height_ * s);
    std::vector<bool> on_hull(size_t{width_} * height_, false);
    const TriangleNumbering& numbering = triangle_ids_->numbering();
    for (size_t i = 0; i < ids.ids.size(); ++i) {
      const uint32_t id = ids.ids[i];
      if (id == 0 || numbering.object_of(id) != object || !hull[numbering.primitive_of(id, object)]) continue;
      on_hull[(i / ids.width / s) * width_ + (i % ids.width) / s] = true;
    }
    for (size_t r = 0; r < distant.rows(); ++r) local_row[r] = !on_hull[distant.row_pixel[r]];
  }
  if (has_local && std::find(local_row.begin(), local_row.end(), true) != local_row.end()) {
    std::vector<bool> keep(size_t{width_} * height_, false);
    for (size_t r = 0; r < distant.rows(); ++r) keep[distant.row_pixel[r]] = local_row[r];
    const RenderingMatrix local = keep_rows(observe(impostors.local, settings_.local_face_size), keep);
    maps.local_layout = local.texels;
    maps.local_rows = uint32_t(local.rows());
    const std::vector<glm::vec3> local_target = row_values(local, segment_layer(gold.local, gold.coverage, threshold));
    std::vector<glm::vec3> alpha_target(local.rows());
    for (size_t r = 0; r < local.rows(); ++r)
      alpha_target[r] =
          glm::vec3(gold.local.pixels()[local.row_pixel[r]].a / gold.coverage.pixels()[local.row_pixel[r]].x, 0.0f,
                    0.0f);
    const bool warm_local = warm && warm->local.size() == local.texels.texel_count();
    std::vector<glm::vec3> warm_rgb, warm_alpha;
    if (warm_local)
      for (const glm::vec4& t : warm->local) warm_rgb.emplace_back(t), warm_alpha.emplace_back(t.a, 0.0f, 0.0f);
    const std::vector<glm::vec3> rgb = solve(local, local_target, warm_rgb);
    const std::vector<glm::vec3> alpha = solve(local, alpha_target, warm_alpha);
    maps.local.resize(rgb.size());
    for (size_t c = 0; c < rgb.size(); ++c) maps.local[c] = glm::vec4(rgb[c], std::min(alpha[c].x, 1.0f));
    const std::vector<glm::vec3> rgb_seen = local.multiply(rgb);
    maps.local_fit = fit_of(rgb_seen, local_target);
    const std::vector<glm::vec3> alpha_seen = local.multiply(alpha);
    // Onto the distant rows: the local rows are those of them the local map draws, in order.
    for (size_t r = 0, l = 0; r < distant.rows(); ++r) {
      if (!local_row[r]) continue;
      if (l >= local.rows() || local.row_pixel[l] != distant.row_pixel[r])
        throw internal_error("the local map's capture covers other pixels than the distant map's");
      local_seen[r] = rgb_seen[l];
      local_alpha[r] = std::clamp(alpha_seen[l].x, 0.0f, 1.0f);
      ++l;
    }
  }

  // The reflector's specular layer as the player draws it from the maps, against the gold one.
  const Image specular = segment_layer(gold.specular, gold.coverage, threshold);
  const Image fresnel = segment_layer(gold.fresnel, gold.coverage, threshold);
  std::vector<glm::vec3> predicted(distant.rows()), target(distant.rows());
  for (size_t r = 0; r < distant.rows(); ++r) {
    const uint32_t p = distant.row_pixel[r];
    const glm::vec3 f(fresnel.pixels()[p]);
    predicted[r] = glm::max(f * (local_seen[r] + (1.0f - local_alpha[r]) * distant_seen[r]), glm::vec3(0.0f));
    target[r] = glm::vec3(specular.pixels()[p]);
  }
  maps.specular_fit = fit_of(predicted, target);
  return maps;
}

}  // namespace rayfold
