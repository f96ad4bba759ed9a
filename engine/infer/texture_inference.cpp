#include "engine/infer/texture_inference.h"

#include <algorithm>
#include <span>

#include <glm/common.hpp>

#include "engine/core/error.h"
#include "engine/core/timing.h"
#include "engine/image/pixel_filter.h"
#include "engine/infer/display_filter.h"
#include "engine/infer/forward_mapping.h"
#include "engine/infer/least_squares.h"
#include "engine/infer/texel_id_capture.h"

namespace rayfold {
namespace {

constexpr size_t kDiffuse = size_t(InferredLayer::Diffuse), kSpecular = size_t(InferredLayer::Specular);

// The squared error of texture x through the rows of `a` against their targets `b`, summed
// over rows and channels in double (with the value count it covers). x is evaluated as the
// codec takes it: negative values (solver undershoot the range penalty left) clamped to black.
void add_error(LayerFit& fit, InferenceMethod method, const RenderingMatrix& a, std::span<const glm::vec3> b,
               std::span<const glm::vec3> x) {
  std::vector<glm::vec3> coded(x.begin(), x.end());
  for (glm::vec3& v : coded) v = glm::max(v, glm::vec3(0.0f));
  const std::vector<glm::vec3> ax = a.multiply(coded);
  double sum = 0;
  for (size_t r = 0; r < ax.size(); ++r) {
    const glm::dvec3 d = glm::dvec3(ax[r]) - glm::dvec3(b[r]);
    sum += glm::dot(d, d);
  }
  fit.squared_error[size_t(method)] += sum;
  if (method == InferenceMethod::LeastSquares) fit.values += 3.0 * double(ax.size());
  if (method == InferenceMethod::RaytracedTexture) fit.traced_values += 3.0 * double(ax.size());
}

std::vector<glm::vec3> rgb(std::span<const glm::vec4> texels) {
  std::vector<glm::vec3> out(texels.size());
  for (size_t i = 0; i < texels.size(); ++i) out[i] = glm::vec3(texels[i]);
  return out;
}

// Level 0 of a traced texture (alpha: the fraction of the texel on the surface), every other
// level and every texel off the surface filled as for forward mapping.
std::vector<glm::vec3> traced_texels(const Image& traced, const TexelLayout& layout) {
  std::vector<glm::vec4> texels(layout.texel_count(), glm::vec4(0.0f));
  for (uint32_t y = 0; y < layout.height; ++y)
    for (uint32_t x = 0; x < layout.width; ++x) texels[layout.column(0, x, y)] = traced.at(int(x), int(y));
  fill_and_build_mips(texels, layout);
  return rgb(texels);
}

// Layers are linear radiance, not LDR: the range penalty's top is the largest value the gold
// layer holds in the rows being fit (at least 1), so it stops overshoot without clipping.
SolveSettings with_range_of(SolveSettings settings, std::span<const std::span<const glm::vec3>> targets) {
  float top = 1.0f;
  for (const auto& rows : targets)
    for (const glm::vec3& b : rows) top = std::max({top, b.x, b.y, b.z});
  settings.range_max = top;
  return settings;
}

// layer_tolerance_scale over the views' rows, the image being the sum of their layers.
using LayerTargets = std::array<std::vector<glm::vec3>, kInferredLayers>;  // a view's rows, per layer
glm::vec3 tolerance_scale_of(std::span<const LayerTargets* const> views, size_t layer) {
  glm::dvec3 image(0.0), own(0.0);
  for (const LayerTargets* targets : views)
    for (size_t r = 0; r < (*targets)[layer].size(); ++r) {
      glm::dvec3 sum(0.0);
      for (size_t l = 0; l < kInferredLayers; ++l) sum += glm::dvec3((*targets)[l][r]);
      const glm::dvec3 mine((*targets)[layer][r]);
      image += sum * sum;
      own += mine * mine;
    }
  return layer_tolerance_scale(image, own);
}

CaptureRequest request_for(size_t object, const Chart& chart, gpu::FilterMode filter, uint32_t w, uint32_t h) {
  CaptureRequest r;
  r.object = object;
  r.texture_width = chart.width;
  r.texture_height = chart.height;
  r.filter = filter;
  r.image_width = w;
  r.image_height = h;
  r.uv_transform = chart.mapping.uv_to_texture;
  r.address_u = chart.mapping.wraps_u ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp;
  r.address_v = chart.mapping.wraps_v ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp;
  return r;
}

}  // namespace

void LayerFit::merge(const LayerFit& o) {
  for (size_t m = 0; m < kInferenceMethods; ++m) squared_error[m] += o.squared_error[m];
  values += o.values;
  traced_values += o.traced_values;
  samples += o.samples;
  renderings += o.renderings;
  captured_pixels += o.captured_pixels;
  wide_pixels += o.wide_pixels;
  solves += o.solves;
  cg_iterations += o.cg_iterations;
  texture_width = std::max(texture_width, o.texture_width);
  texture_height = std::max(texture_height, o.texture_height);
}

// One object's view of one sample: its display-resolution matrix over the pixels the gold
// coverage lets constrain it, and the segmented layers at those rows.
struct TextureInference::View {
  RenderingMatrix matrix;
  RenderingMatrix bilinear;  // level 0 at display resolution, for the forward-mapping baseline
  std::array<std::vector<glm::vec3>, kInferredLayers> target;
  std::array<Image, kInferredLayers> segmented;
  size_t sample = 0;
};

TextureInference::TextureInference(gpu::Context& context, const Scene& cut_scene,
                                   std::vector<std::optional<Chart>> charts, uint32_t width, uint32_t height,
                                   const InferenceSettings& settings)
    : context_(context),
      capture_(std::make_unique<TexelIdCapture>(context, cut_scene)),
      charts_(std::move(charts)),
      width_(width),
      height_(height),
      settings_(settings),
      views_(charts_.size()),
      fits_(charts_.size()) {
  for (auto& w : warm_) w.resize(charts_.size());
}

TextureInference::~TextureInference() = default;

bool TextureInference::observe(size_t object, const Scene& posed, const Camera& camera, const ObjectGold& gold,
                               size_t sample) {
  if (object >= charts_.size() || !charts_[object])
    throw internal_error("texture inference of object {}, which has no chart in this block", object);
  const Chart& chart = *charts_[object];
  if (gold.coverage.width() != int(width_) || gold.coverage.height() != int(height_))
    throw internal_error("gold coverage of {}x{} for a {}x{} display grid", gold.coverage.width(),
                         gold.coverage.height(), width_, height_);
  const uint32_t s = uint32_t(std::max(1, settings_.supersampling));

  auto start = Clock::now();
  CaptureStats capture_stats;
  const RenderingMatrix supersampled =
      capture_->capture(posed, camera, request_for(object, chart, settings_.filter, width_ * s, height_ * s),
                        &capture_stats);
  std::vector<bool> constrains(size_t{width_} * height_, false);
  for (size_t p = 0; p < constrains.size(); ++p)
    constrains[p] = gold.coverage.pixels()[p].x >= settings_.coverage_threshold;
  const DisplayFilterSettings display{.supersampling = settings_.supersampling,
                                      .coverage_threshold = settings_.coverage_threshold};
  View view;
  view.matrix = keep_rows(filter_to_display(supersampled, PixelFilter(), display), constrains);
  view.sample = sample;
  seconds_.capture += seconds_since(start);
  if (view.matrix.rows() == 0) return false;  // seen by the block, but too little of any pixel at this sample

  const Image* layers[kInferredLayers] = {&gold.diffuse, &gold.specular};
  for (size_t l = 0; l < kInferredLayers; ++l) {
    view.segmented[l] = segment_layer(*layers[l], gold.coverage, settings_.coverage_threshold);
    view.target[l] = row_values(view.matrix, view.segmented[l]);
    LayerFit& fit = fits_[object][l];
    fit.samples += 1;
    fit.renderings += int(capture_stats.renderings);
    fit.captured_pixels += int64_t(supersampled.rows());
    fit.wide_pixels += capture_stats.wide_pixels;
    fit.texture_width = view.matrix.texels.width;
    fit.texture_height = view.matrix.texels.height;
  }
  if (settings_.forward_mapping) {
    // Forward mapping reads where texels land off a bilinear matrix at display resolution.
    start = Clock::now();
    view.bilinear =
        capture_->capture(posed, camera, request_for(object, chart, gpu::FilterMode::Bilinear, width_, height_));
    seconds_.baselines += seconds_since(start);
  }
  views_[object].push_back(std::move(view));
  return true;
}

std::vector<uint8_t> TextureInference::texel_levels_to_trace(size_t object) const {
  if (object >= views_.size() || views_[object].empty())
    throw internal_error("texels to trace of object {}, which has no observation in this group", object);
  // Off-surface texels the rows use are filled from the pull pyramid's nearest defined parent:
  // a few texels of margin keep those parents' inputs traced for texels beside the surface.
  constexpr uint32_t kFillMargin = 4;
  return level0_finest_levels(views_[object].back().matrix, kFillMargin);
}

void TextureInference::measure_traced(size_t object, const Image& diffuse, const Image& specular) {
  if (object >= views_.size() || views_[object].empty())
    throw internal_error("ray-traced texture of object {}, which has no observation in this group", object);
  const auto start = Clock::now();
  const View& view = views_[object].back();
  const Image* traced[kInferredLayers] = {&diffuse, &specular};
  for (size_t l = 0; l < kInferredLayers; ++l)
    add_error(fits_[object][l], InferenceMethod::RaytracedTexture, view.matrix, view.target[l],
              traced_texels(*traced[l], view.matrix.texels));
  seconds_.baselines += seconds_since(start);
}

GroupTextures TextureInference::solve_group() {
  GroupTextures group;
  SolveSettings solve;
  solve.tolerance = settings_.tolerance;
  for (size_t o = 0; o < views_.size(); ++o) {
    const std::vector<View>& views = views_[o];
    if (views.empty()) continue;
    ObjectTextures& out = group.objects.emplace_back();
    out.object = o;
    out.layout = views.front().matrix.texels;
    std::array<LayerFit, kInferredLayers>& fit = fits_[o];

    // The specular layer depends on the viewpoint: one solve per sample.
    for (const View& v : views) {
      const auto start = Clock::now();
      SolveSettings settings = with_range_of(solve, std::vector<std::span<const glm::vec3>>{v.target[kSpecular]});
      const LayerTargets* targets = &v.target;
      settings.tolerance_scale = tolerance_scale_of({&targets, 1}, kSpecular);
      SolveResult specular = solve_textures(context_, v.matrix, v.target[kSpecular], settings, warm_[kSpecular][o]);
      seconds_.solve += seconds_since(start);
      warm_[kSpecular][o] = specular.texels;
      fit[kSpecular].solves += 1;
      fit[kSpecular].cg_iterations += specular.iterations;
      add_error(fit[kSpecular], InferenceMethod::LeastSquares, v.matrix, v.target[kSpecular], specular.texels);
      out.samples.push_back(v.sample);
      out.specular.push_back(std::move(specular.texels));
    }

    // The diffuse layer is view-independent: one solve from every viewpoint of the group.
    std::vector<Observation> observations;
    std::vector<std::span<const glm::vec3>> targets;
    std::vector<const LayerTargets*> layers;
    for (const View& v : views) {
      observations.push_back({&v.matrix, v.target[kDiffuse]});
      targets.push_back(v.target[kDiffuse]);
      layers.push_back(&v.target);
    }
    const auto start = Clock::now();
    SolveSettings settings = with_range_of(solve, targets);
    settings.tolerance_scale = tolerance_scale_of(layers, kDiffuse);
    SolveResult diffuse = solve_textures(context_, observations, settings, warm_[kDiffuse][o]);
    seconds_.solve += seconds_since(start);
    warm_[kDiffuse][o] = diffuse.texels;
    fit[kDiffuse].solves += 1;
    fit[kDiffuse].cg_iterations += diffuse.iterations;
    for (const View& v : views)
      add_error(fit[kDiffuse], InferenceMethod::LeastSquares, v.matrix, v.target[kDiffuse], diffuse.texels);
    out.diffuse = std::move(diffuse.texels);

    if (settings_.forward_mapping) {
      const auto baseline_start = Clock::now();
      for (const View& v : views)
        add_error(fit[kSpecular], InferenceMethod::ForwardMapping, v.matrix, v.target[kSpecular],
                  rgb(forward_map(v.bilinear, v.segmented[kSpecular], out.layout)));
      // One view-independent forward-mapped texture from every viewpoint, like the solve.
      std::vector<ForwardView> sources;
      for (const View& v : views) sources.push_back({&v.bilinear, &v.segmented[kDiffuse]});
      const std::vector<glm::vec3> texels = rgb(forward_map(sources, out.layout));
      for (const View& v : views)
        add_error(fit[kDiffuse], InferenceMethod::ForwardMapping, v.matrix, v.target[kDiffuse], texels);
      seconds_.baselines += seconds_since(baseline_start);
    }
    out.fit = fit;
  }
  group.seconds = seconds_;
  for (auto& views : views_) views.clear();
  std::fill(fits_.begin(), fits_.end(), std::array<LayerFit, kInferredLayers>{});
  seconds_ = {};
  return group;
}

}  // namespace rayfold
