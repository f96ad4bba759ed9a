#pragma once
// The interactive front end of rayfold-play (docs/design.md, "The player"): a GLFW window with a
// Vulkan swapchain that shows the Player's frames, moves through the parameters by keyboard and
// mouse, and overlays the parameter values and the frame timing. window.cpp lists the controls.

#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "engine/gpu/context.h"
#include "player/playback_content.h"
#include "player/player.h"
#include "player/trajectory.h"

namespace rayfold::player {

struct WindowOptions {
  ParameterPoint start;            // initial point (empty: first sample)
  size_t frames = 0;               // exit after this many presented frames (0: until closed)
  std::filesystem::path capture;   // if set: write the last presented frame as PNG, read back from the swapchain image
  uint32_t width = 0, height = 0;  // initial window size; 0: the content's frame size
};
// The capture is read back from the swapchain image before the overlay is drawn over it, so it
// holds exactly the picture and compares with headless frames.

// Opens the window, creates the Vulkan context with the surface extensions GLFW needs
// (device preference/validation from `device`), a Player with `settings`, and runs the loop.
// Returns the process exit code. Throws rayfold::Error (engine/core/error.h) with one line
// for problems such as no display ("cannot open a window: ...").
int play_in_window(const PlaybackContent& content, const gpu::ContextOptions& device, const PlayerSettings& settings,
                   const WindowOptions& options);

}  // namespace rayfold::player
