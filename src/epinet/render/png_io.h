// PNG frames through libpng (RGB8, no alpha).
#pragma once

#include <string>

#include "epinet/render/image.h"

namespace epinet::render {

// Writes `img` to `path` atomically (temporary file, then rename). `compression` is zlib's
// level 0–9; 1 (fast) keeps frame dumps from dominating the render time.
// @throws std::runtime_error if the file cannot be written.
void WritePng(const std::string& path, const Image& img, int compression = 1);

// Reads an 8-bit PNG (grey, grey+alpha, RGB or RGBA; palette expanded), alpha dropped.
// @throws std::runtime_error naming the file if it is missing or not a valid PNG.
Image ReadPng(const std::string& path);

}  // namespace epinet::render
