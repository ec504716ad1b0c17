// Internal image-blob helpers beside the public encodePng/decodeImage.
#pragma once

#include <string>
#include <vector>

#include "realbrush/db/library.hpp"

namespace realbrush::db {

/// Throws Error naming `what` unless the blob's size and header dimensions are within limits.
void checkImageHeader(const std::vector<std::uint8_t>& bytes, const BlobLimits& limits,
                      const std::string& what, ImageHeader* out = nullptr);
/// decodeImage with explicit cv::imdecode flags (captures apply EXIF orientation).
cv::Mat decodeImage(const std::vector<std::uint8_t>& bytes, const BlobLimits& limits,
                    const std::string& what, int flags);

}  // namespace realbrush::db
