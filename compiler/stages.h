#pragma once
// The stages of rayfold-compile, one file each; main.cpp parses the command line and calls them.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/codec/level_image.h"
#include "engine/gpu/context.h"
#include "engine/gpu/sampler.h"

namespace rayfold::compiler {

struct GlobalOptions {
  gpu::ContextOptions device;
};

// `space`: loads the space and its scene, checks they fit together, prints a summary.
int run_space(const std::filesystem::path& space_file);

struct PreviewOptions {
  std::filesystem::path space_file;
  std::filesystem::path out_dir;
  std::string samples = "0";         // a sample list, e.g. "0-3,9"
  std::optional<int> width, height;  // default: the space's image size
};
// `preview`: rasterizes the scene at parameter samples to PNGs and writes preview.json.
int run_preview(const GlobalOptions& global, const PreviewOptions& options);

struct RenderOptions {
  std::filesystem::path space_file;
  std::filesystem::path work_dir;
  std::string samples;     // empty: every sample of the space
  std::optional<int> spp;  // default: the space's samples_per_pixel
  unsigned threads = 0;    // 0: all cores
};
// `render`: gold-standard layers of each sample into DIR/samples/<i>/gold.exr, skipping
// samples already rendered with the same inputs; adds the `render` section to DIR/report.json.
int run_render(const RenderOptions& options);

struct ImportOptions {
  std::filesystem::path space_file;
  std::filesystem::path work_dir;
  std::filesystem::path from_dir;
  std::string samples;                       // empty: every sample of the space
  std::string pattern = "sample_{:04}.exr";  // file name of sample i in from_dir (fmt syntax)
};
// `import`: layered EXRs from another renderer (Blender Cycles multi-layer with Cryptomatte,
// or the plain layout of docs/layers.md) into the same DIR/samples/<i>/gold.exr layout.
int run_import(const ImportOptions& options);

struct InferOptions {
  std::filesystem::path space_file;
  std::filesystem::path work_dir;
  std::string samples;                                    // empty: every sample of the space
  gpu::FilterMode filter = gpu::FilterMode::Anisotropic;  // the sampler the player will use
  float coverage_threshold = 0.5f;                        // gold coverage a pixel needs to be a constraint
  double max_texels_per_pixel = 4.0;                      // resolution cap: used texels per covered pixel
  float tolerance = 1e-3f;                                // CG's relative normal-equations residual
  bool baselines = true;                                  // forward mapping and ray-traced textures too
  int baseline_spp = 16;                                  // paths per texel of the ray-traced baseline
  unsigned threads = 0;                                   // for the ray-traced baseline; 0: all cores
};
// `infer`: charts per block, rendering matrices per object and sample, and the least-squares
// textures of every layer into DIR/samples/<i>/textures/<object>.<layer>.exr (resumable per
// diffuse group); adds the `infer` section to DIR/report.json.
int run_infer(const GlobalOptions& global, const InferOptions& options);

struct EnvmapOptions {
  std::filesystem::path space_file;
  std::filesystem::path work_dir;
  std::string samples;      // empty: every sample of the space
  uint32_t face_size = 0;   // the distant maps' faces (the local ones half); 0: from the image size
  float tolerance = 1e-3f;  // CG's relative normal-equations residual
  float pyramid_weight = 10.0f;  // the maps' pyramidal term (EnvironmentInferenceSettings)
};
// `envmap`: the local and distant cube maps of every reflector (the space's `envmap` objects) at
// every sample into DIR/samples/<i>/envmap/<object>.{local,distant}.exr, from the gold layers'
// reflection layers (resumable per sample); adds the `envmap` section to DIR/report.json.
int run_envmap(const GlobalOptions& global, const EnvmapOptions& options);

struct EncodeOptions {
  std::filesystem::path space_file;
  std::filesystem::path work_dir;
  std::filesystem::path out;                         // the .rfpack
  std::optional<double> ratio;                       // raw gold frames (w·h·3·samples) : counted bytes
  std::optional<uint64_t> bytes;                     // or the counted bytes directly
  codec::LevelCodec codec = codec::LevelCodec::Dct;  // 2D codec of the level images
  double alpha = 1.25;                               // no object's MSE above alpha × the mean
  bool adaptive = true;                              // adaptive pyramid schedules
  bool combine_layers = false;                       // code diffuse + specular as one layer (for comparison)
  bool envmaps = true;                               // reflectors' reflections as their environment maps
  uint32_t decimate = 0;                             // code textures at 1/2^decimate resolution per axis
  bool evaluate = true;                              // rasterize the decoded content against gold
  std::string eval_samples;                          // empty: every sample
  unsigned threads = 0;
};
// `encode`: the inferred textures of every sample into one .rfpack (Laplacian pyramids per
// object, block and layer; storage allocation under the target), then the decoded content
// rasterized against the gold frames; adds the `encode` section to DIR/report.json.
int run_encode(const GlobalOptions& global, const EncodeOptions& options);

struct ReportOptions {
  std::filesystem::path space_file;
  std::filesystem::path work_dir;                // with the gold renders of the played samples
  std::vector<std::filesystem::path> play_dirs;  // `rayfold-play --headless --out` folders, each naming its pack
  std::filesystem::path out;                     // report.html
};
// `report`: one self-contained HTML page over headless playback runs: the first run's frames
// beside their gold frames with PSNR and timing, every run's pack sizes and compression ratio,
// and mean played PSNR against ratio. Checks every input before writing; writes atomically.
int run_report(const ReportOptions& options);

// `inspect`: what an .rfpack holds and where its bytes go.
int run_inspect(const std::filesystem::path& pack);

}  // namespace rayfold::compiler
