#pragma once
// A parameterized image space (space.json, docs/space-format.md): which scene and camera, the
// image settings, and the dimensions along which the imagery varies. Samples are numbered with
// the first dimension fastest, linear = i0 + n0·(i1 + n1·(i2 + …)); parameter blocks tile the
// sample grid and are numbered the same way over the grid of blocks.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/scene/scene.h"

namespace rayfold {

enum class DimensionKind { Animation, CameraOrbit, LightPendulum, NodeRotation };

const char* dimension_kind_name(DimensionKind kind);  // as space.json spells it

struct Dimension {
  std::string name;
  DimensionKind kind = DimensionKind::Animation;
  int samples = 1;
  // What it drives: the animation (animation), the light's node name (light_pendulum) or the
  // node (node_rotation); empty for camera_orbit, which moves the space's camera.
  std::string target;
  glm::vec3 center{0.0f};            // camera_orbit: orbit centre; light_pendulum: pivot (world)
  glm::vec3 axis{0.0f, 1.0f, 0.0f};  // rotation axis in world space, unit length
  // The parameter's range: degrees for the rotating kinds (±amplitude for light_pendulum),
  // seconds for animation (the animation's own range, filled in by ParameterSpace::bind).
  double start = 0.0;
  double end = 0.0;
  // Filled by ParameterSpace::bind. A *viewpoint* dimension changes nothing but the camera's
  // placement (camera_orbit; an animation or node_rotation whose nodes' subtrees hold no
  // object and no light): view-independent layers are then the same along it, so the diffuse
  // layer is solved once across it from every viewpoint (thesis eq. 3.7).
  bool viewpoint = false;
  // What applying it moves, by node name: the camera and every object and light below a moved
  // node (for `rayfold-compile space`, so a user can split an animation that moves both).
  std::vector<std::string> moves;

  // A full turn (|end − start| = 360° on camera_orbit or node_rotation): the samples are
  // start + i·360°/N with the end excluded, and the dimension is cyclic.
  bool wraps() const;
  // The parameter at index i along this dimension (degrees or seconds).
  double value(int i) const;
  // The same between samples: a continuous index in [0, samples − 1] (the player's --blend).
  double value_at(double i) const;
};

struct ImageSettings {
  int width = 0;
  int height = 0;
  int supersampling = 1;  // rendered at width·s × height·s, then box-filtered down
};

// How the gold frames are sampled beyond their sample count (GoldRenderSettings has the
// meaning of each): Blender Cycles' defaults.
struct RenderQuality {
  double clamp_direct = 0.0;     // 0: off
  double clamp_indirect = 10.0;  // 0: off
  double noise_threshold = 0.0;  // 0: no adaptive sampling, every pixel takes samples_per_pixel
  int min_samples = 16;          // with a noise threshold: at most samples_per_pixel
};

// An object whose reflections get environment maps (the space's `envmap` field,
// docs/space-format.md), with the objects near it whose reflections in it are its local layer.
struct EnvironmentMapObject {
  std::string object;
  std::vector<std::string> near;
  // Filled by bind(): indices into Scene::objects.
  int index = -1;
  std::vector<int> near_indices;
};

// The objects that get environment maps when a space does not list them: opaque, non-emissive
// materials of roughness ≤ 0.5 that are metallic (≥ 0.5) or smooth (roughness ≤ 0.2). Rougher
// reflections blur into what a texture holds; glass is left to hybrid rendering.
bool is_reflective(const Material& material);

class ParameterSpace {
 public:
  // Throw bad-input Errors naming the file and the field for anything malformed.
  static ParameterSpace load(const std::filesystem::path& path);
  // base_dir resolves the relative scene path; source_name is the file named in errors.
  static ParameterSpace parse(std::string_view text, const std::filesystem::path& base_dir,
                              const std::string& source_name);

  const std::string& source() const { return source_; }
  const std::filesystem::path& scene_path() const { return scene_path_; }
  const std::string& camera_name() const { return camera_name_; }  // empty: the first camera
  const ImageSettings& image() const { return image_; }
  int samples_per_pixel() const { return samples_per_pixel_; }
  const RenderQuality& render_quality() const { return render_quality_; }
  const std::vector<Dimension>& dimensions() const { return dimensions_; }
  // The reflectors, once bound: the `envmap` field's list, or without one every object whose
  // material is_reflective, in scene order.
  const std::vector<EnvironmentMapObject>& environment_maps() const { return environment_maps_; }

  size_t sample_count() const { return sample_count_; }
  std::vector<int> multi_index(size_t linear) const;
  size_t linear_index(std::span<const int> index) const;
  std::vector<double> parameter_values(size_t linear) const;  // Dimension::value per dimension

  // Blocks: block_size() per dimension, already clamped to the dimension's sample count.
  // Objects use staggered block origins (thesis 4.7) so that a path through parameter space
  // does not cross every object's block boundary at the same sample: grid `stagger` s of
  // kBlockStaggers starts its blocks s/kBlockStaggers of a block later along every dimension
  // that has more than one block (its first block is then a partial one).
  // `"stagger": false` in space.json puts every object on grid 0 (aligned blocks), the
  // comparison the player's benchmark makes.
  static constexpr int kBlockStaggers = 2;
  int block_grids() const { return block_grids_; }
  int stagger_of_object(size_t object) const { return static_cast<int>(object % size_t(block_grids_)); }
  const std::vector<int>& block_size() const { return block_size_; }
  std::vector<int> block_origin(int stagger = 0) const;  // where block 1 starts, modulo the size
  std::vector<int> block_grid(int stagger = 0) const;    // blocks per dimension
  size_t block_count(int stagger = 0) const;
  size_t block_of(size_t linear, int stagger = 0) const;
  struct BlockRange {
    std::vector<int> first;  // the block's first sample index per dimension
    std::vector<int> count;  // its extent per dimension (smaller at the edges)
  };
  BlockRange block_range(size_t block, int stagger = 0) const;
  std::vector<size_t> block_samples(size_t block, int stagger = 0) const;  // linear indices, ascending

  // Resolves the camera and every dimension's target against the scene (bad input for unknown
  // names), fills in animation time ranges, and records the scene's as-loaded node transforms
  // that apply() starts from.
  void bind(const Scene& scene);
  Scene load_scene();  // load_gltf(scene_path()), then bind
  bool bound() const { return bound_; }
  int camera_index() const { return camera_index_; }  // into Scene::cameras, once bound

  // Poses the scene as sample `linear`: back to the recorded transforms, then each dimension in
  // order, each acting on the placement the ones before it left, then world transforms. `scene`
  // is the one bound or a copy of it (or of another load of the same file).
  void apply(Scene& scene, size_t linear) const;
  // The same at a continuous sample index per dimension, between the samples.
  void apply_at(Scene& scene, std::span<const double> index) const;

 private:
  std::string source_;
  std::filesystem::path scene_path_;
  std::string camera_name_;
  ImageSettings image_;
  int samples_per_pixel_ = 64;
  RenderQuality render_quality_;
  std::vector<Dimension> dimensions_;
  std::optional<std::vector<EnvironmentMapObject>> listed_environment_maps_;  // the field, if given
  std::vector<EnvironmentMapObject> environment_maps_;
  std::vector<int> block_size_;
  int block_grids_ = kBlockStaggers;
  size_t sample_count_ = 1;

  // Filled by bind().
  bool bound_ = false;
  int camera_index_ = -1;
  std::vector<int> target_index_;  // per dimension: animation, light, node or camera index

  void classify_motion(const Scene& scene, size_t dimension);  // Dimension::viewpoint and moves
  void bind_environment_maps(const Scene& scene);
  std::vector<Node> base_nodes_;
};

// Parses a sample selection such as "0-15,40" (inclusive ranges and single indices, comma
// separated) against a space of `count` samples; returns the indices sorted without repeats.
// Throws a usage Error for a malformed list or an index out of range.
std::vector<size_t> parse_sample_list(std::string_view list, size_t count);
// The inverse: indices as the shortest such list ("0-3,8-11,40"), sorted, repeats dropped.
std::string format_sample_list(std::span<const size_t> samples);

}  // namespace rayfold
