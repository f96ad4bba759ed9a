#pragma once
// Headless playback: a trajectory through parameter space rendered without a display, every
// frame written as PNG (and EXR on request) and the timing summarized in timing.json.

#include <filesystem>
#include <string>

#include "engine/gpu/context.h"
#include "player/player.h"

namespace rayfold::player {

struct HeadlessOptions {
  std::string trajectory = "diagonal";  // "diagonal" or a trajectory file (trajectory.h)
  size_t frames = 0;          // 0: the diagonal visits each sample of the longest dimension; a file as written
  std::filesystem::path out;  // frame-0000.png, …, timing.json
  bool exr = false;           // also frame-0000.exr: linear radiance
  bool predecoded = false;    // decode every texture first, then time drawing only
  bool write_frames = true;
};

// Returns the process exit code.
int play_headless(const PlaybackContent& content, const gpu::ContextOptions& device, const PlayerSettings& settings,
                  const HeadlessOptions& options);

// The points of `options.trajectory` for content with `samples` per dimension.
std::vector<ParameterPoint> trajectory_points(const HeadlessOptions& options, std::span<const uint32_t> samples);

}  // namespace rayfold::player
