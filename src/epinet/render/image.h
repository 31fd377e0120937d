// An RGB8 image, rows top-down (the order PNG and ffmpeg's rawvideo expect).
#pragma once

#include <cstdint>
#include <vector>

namespace epinet::render {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width × height × 3, row-major, top row first

  Image() = default;
  Image(int w, int h) : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3, 0) {}
  std::uint8_t* row(int y) { return rgb.data() + static_cast<size_t>(y) * width * 3; }
  const std::uint8_t* row(int y) const { return rgb.data() + static_cast<size_t>(y) * width * 3; }
};

// Variance of all channel values (0 for a blank, single-colour image).
double PixelVariance(const Image& img);
// Mean absolute difference per channel value between two images of the same size.
// @throws std::invalid_argument if the sizes differ.
double MeanAbsDifference(const Image& a, const Image& b);

}  // namespace epinet::render
