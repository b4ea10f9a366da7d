#ifndef POINTCULL_TOOLS_SIM_PNG_WRITER_H_
#define POINTCULL_TOOLS_SIM_PNG_WRITER_H_

// A minimal PNG writer (8-bit RGB, uncompressed deflate blocks) for pictures in the docs: no image
// library is among the project's dependencies, and these images are small.

#include <cstdint>
#include <string>
#include <vector>

#include "pointcull/status.h"
#include "sim/renderer.h"

namespace pointcull::sim {

Status WritePng(const std::string& path, int width, int height, const std::vector<std::uint8_t>& rgb);

/// The frame's colour image (black where there is no depth) and its label image (floor grey, each
/// object class its own colour, no hit black), side by side, every `step`-th pixel (2 halves it).
Status WriteFramePng(const std::string& path, const SimFrame& frame, int step = 1);

}  // namespace pointcull::sim

#endif  // POINTCULL_TOOLS_SIM_PNG_WRITER_H_
