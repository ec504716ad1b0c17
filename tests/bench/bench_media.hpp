// Bench support shared by bench_paint and bench_quality: the medium they paint with and the
// S-curve they paint. Media: the extracted sample library (REALBRUSH_BENCH_LIBRARY, else
// REALBRUSH_SAMPLES_DIR/extracted.rblib; medium REALBRUSH_BENCH_MEDIUM, default oil) when
// present, else the synthetic test media; the label says which.
#pragma once

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "realbrush/runtime/library_index.hpp"
#include "synthetic_media.hpp"

namespace realbrush::bench {

inline std::filesystem::path libraryFile() {
  if (const char* e = std::getenv("REALBRUSH_BENCH_LIBRARY")) return e;
  return std::filesystem::path(REALBRUSH_SAMPLES_DIR) / "extracted.rblib";
}

inline std::string mediumName() {
  if (const char* e = std::getenv("REALBRUSH_BENCH_MEDIUM")) return e;
  return "oil";
}

struct Media {
  std::optional<runtime::MediumIndex> index;
  std::string label;
};

/// Loaded once per process.
inline Media& media() {
  static Media m = [] {
    Media x;
    const std::filesystem::path f = libraryFile();
    if (std::filesystem::exists(f)) {
      try {
        x.index = runtime::MediumIndex::load(f, mediumName());
        x.label = f.filename().string() + ":" + mediumName();
        return x;
      } catch (const std::exception&) {
      }
    }
    x.index = test::indexOf(test::syntheticSet());
    x.label = "synthetic";
    return x;
  }();
  return m;
}

/// A gentle S-curve of about `length` px starting at `origin`.
inline runtime::Polyline curve(cv::Point2f origin, float length) {
  runtime::Polyline p;
  const int n = static_cast<int>(length / 2);
  for (int i = 0; i <= n; ++i) {
    const float t = float(i) / n;
    p.emplace_back(origin.x + 0.9f * length * t, origin.y + 0.12f * length * std::sin(6.2832f * t));
  }
  return p;
}

}  // namespace realbrush::bench
