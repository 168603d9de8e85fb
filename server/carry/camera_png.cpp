#include "server/carry/camera_png.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

#include "core/devices/devices.hpp"

namespace cocarry::server {
namespace {

std::string encode(const cv::Mat& bgr) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", bgr, bytes)) throw std::runtime_error("PNG encoding failed");
  return std::string(bytes.begin(), bytes.end());
}

void check(const RgbdFrame& frame) {
  const auto pixels = static_cast<std::size_t>(frame.intrinsics.width) * frame.intrinsics.height;
  if (pixels == 0 || frame.rgb.size() != pixels * 3 || frame.depth_m.size() != pixels)
    throw std::invalid_argument("RGB-D frame of " + std::to_string(frame.intrinsics.width) + "x" +
                                std::to_string(frame.intrinsics.height) + " has inconsistent buffers");
}

}  // namespace

std::string rgb_png(const RgbdFrame& frame) {
  check(frame);
  const cv::Mat rgb(frame.intrinsics.height, frame.intrinsics.width, CV_8UC3,
                    const_cast<std::uint8_t*>(frame.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return encode(bgr);
}

std::string depth_png(const RgbdFrame& frame) {
  check(frame);
  const int w = frame.intrinsics.width, h = frame.intrinsics.height;
  float lo = INFINITY, hi = 0;
  for (float d : frame.depth_m)
    if (std::isfinite(d) && d > 0) lo = std::min(lo, d), hi = std::max(hi, d);
  cv::Mat gray(h, w, CV_8UC1, cv::Scalar(0));
  cv::Mat valid(h, w, CV_8UC1, cv::Scalar(0));
  const float span = hi > lo ? hi - lo : 1.0f;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float d = frame.depth_m[static_cast<std::size_t>(y) * w + x];
      if (!(std::isfinite(d) && d > 0)) continue;
      gray.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::lround(255.0f * (d - lo) / span));
      valid.at<std::uint8_t>(y, x) = 255;
    }
  cv::Mat colour;
  cv::applyColorMap(gray, colour, cv::COLORMAP_JET);
  cv::Mat out(h, w, CV_8UC3, cv::Scalar(0, 0, 0));
  colour.copyTo(out, valid);
  return encode(out);
}

}  // namespace cocarry::server
