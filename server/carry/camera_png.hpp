#pragma once
// PNG images of an RGB-D frame for GET /api/camera/{rgb,depth}.png (OpenCV stays in the .cpp).

#include <string>

namespace cocarry {
struct RgbdFrame;
}

namespace cocarry::server {

// The colour image as PNG bytes. Precondition: the frame has width*height*3 rgb bytes.
std::string rgb_png(const RgbdFrame& frame);

// The depth image colour-mapped (near = blue ... far = red over [min, max] of the valid
// depths) with invalid pixels (depth 0 or not finite) black, as PNG bytes.
std::string depth_png(const RgbdFrame& frame);

}  // namespace cocarry::server
