// The sample-media maker: seeded fake photographs of three media with ground truth, and the
// loader that puts them into a media library. See samples/README.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "realbrush/samples/ground_truth.hpp"

namespace realbrush::samples {

struct MakeOptions {
  std::filesystem::path out;  ///< created if missing; files of a previous run are replaced
  std::uint64_t seed = 7;
  std::vector<std::string> media = {"oil", "watercolor", "charcoal"};
  /// Small subset at half size for fast tests: 6 shapes, 2 smudge pairs and (wet media)
  /// 2 smear pairs per medium.
  bool quick = false;
};

/// Counts of the full set (per medium); quick makes fewer.
inline constexpr int kShapesPerMedium = 24;
inline constexpr int kSmearPairsPerWetMedium = 10;
inline constexpr int kSmudgePairsPerMedium = 10;

/// Writes photos, sidecars, ground-truth PNGs and manifest.json (last) into opts.out and
/// returns the manifest. Deterministic: the same options give byte-identical files.
/// Throws Error on bad options (unknown medium) or unwritable output.
SampleManifest makeSamples(const MakeOptions& opts);

struct LoadOptions {
  std::filesystem::path samples;  ///< a directory made by makeSamples
  std::filesystem::path library;  ///< created if missing
  /// Replace media of the same name already in the library (otherwise that is an error).
  bool replace = false;
};
struct LoadReport {
  int media = 0, captures = 0, shapes = 0, smears = 0, smudges = 0;
};
/// Imports every photo as a capture (source "samples", the original JPEG bytes) and one
/// exemplar per sample with its annotation (region, rough spines, before capture for pairs;
/// masks left empty so extraction suggests them), all in one transaction.
LoadReport loadSamples(const LoadOptions& opts);

}  // namespace realbrush::samples
