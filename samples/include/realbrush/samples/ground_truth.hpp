// Ground truth of the generated sample media: what the maker knows about every exemplar it
// painted, written beside the photos for tests only (the loader never gives it to extraction).
//
// Layout of a samples directory (every path in the JSON is relative to it):
//   manifest.json                    everything below, for all media (compact JSON, 0.01 px)
//   <medium>/<photo>.jpg             the "photographs" (JPEG quality 90)
//   <medium>/<photo>.json            sidecar: the same exemplar records, for that photo only
//                                    ("before" photos have none: their pair names them)
//   <medium>/gt/<exemplar>-*.png     masks and operators, in the exemplar's REGION frame
//
// Sidecar / manifest JSON (format_version 1):
//   { "format_version": 1, "seed": 7, "media": ["oil", ...],
//     "photos": [ {"file": "oil/shapes-00.jpg", "medium": "oil", "kind": "shapes"|"pair"|"before",
//                  "width": 3000, "height": 2000} ... ],
//     "exemplars": [ {
//        "name": "oil-shape-03", "medium": "oil", "role": "shape"|"smear"|"smudge",
//        "photo": "oil/shapes-00.jpg", "before_photo": "" | "oil/smear-02-before.jpg",
//        "before_shift": [dx, dy],            // before photo px + shift = photo px (pairs)
//        "region": [x, y, w, h],              // capture px, the exemplar's part of the photo
//        "crossing_angle_deg": 0,             // pairs: angle between the two spines
//        "rough_spine": [[x,y],...],          // what a user would draw (foreground), capture px
//        "rough_background_spine": [[x,y],...],  // pairs only
//        "foreground": {"spine": [[x,y],...], "width": [w,...], "mask": "oil/gt/...-mask.png"},
//        "background": {"spine": [], "width": [], "mask": ""},  // pairs: the blue stroke
//        "smear_operator": "" | "oil/gt/...-smear.png",
//        "smudge_operator": "" | "oil/gt/...-smudge.png" } ... ] }
//
// Masks are 8-bit PNG, 0/255, the size of `region` (pixel (0,0) = capture (region.x, region.y)).
// A mask is "pigment density > kMaskDensityThreshold" of that stroke. For smudge pairs the
// foreground is the finger/dry-brush path: its mask is the footprint the tool swept.
// Operators are 16-bit PNG, value/65535 in 0..1, region frame:
//   smear:  fraction of background (blue) pigment in the paint, inside F; 0 outside F.
//   smudge: background pigment moved or left by the smudge relative to the stroke's full
//           density, inside F; 0 outside F.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace realbrush::samples {

/// Pigment density (0..1 of a stroke's full density) above which a pixel is in a mask.
inline constexpr float kMaskDensityThreshold = 0.08f;
inline constexpr int kFormatVersion = 1;

/// Bad or missing ground-truth files: the message names the file and the record.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SampleStroke {
  std::vector<cv::Point2f> spine;  ///< true spine, dense (~1 px), capture px, start to end
  std::vector<float> width;        ///< full width at each spine point, px
  std::string mask_file;           ///< relative path; empty when the stroke is absent
  bool empty() const { return spine.empty(); }
};

struct SampleExemplar {
  std::string name;                ///< unique in the manifest, e.g. "oil-smear-04"
  std::string medium;
  std::string role;                ///< "shape", "smear", "smudge" (db::roleFromString text)
  std::string photo_file;          ///< the capture it lives in
  std::string before_photo_file;   ///< pairs: the background stroke before the crossing
  cv::Point2f before_shift{0, 0};  ///< before px + shift = photo px
  cv::Rect region;                 ///< in the photo, capture px
  double crossing_angle_deg = 0;   ///< pairs
  std::vector<cv::Point2f> rough_spine;             ///< true spine + seeded jitter, sparse
  std::vector<cv::Point2f> rough_background_spine;  ///< pairs
  SampleStroke foreground;         ///< the shape stroke; red stroke (smear); smudge path
  SampleStroke background;         ///< pairs: the blue stroke
  std::string smear_operator_file;
  std::string smudge_operator_file;
};

struct SamplePhoto {
  std::string file;
  std::string medium;
  std::string kind;  ///< "shapes" (a sheet of isolated strokes), "pair", "before"
  int width = 0, height = 0;
};

struct SampleManifest {
  std::filesystem::path dir;       ///< the samples directory the paths are relative to
  std::uint64_t seed = 0;
  std::vector<std::string> media;
  std::vector<SamplePhoto> photos;
  std::vector<SampleExemplar> exemplars;
};

/// Reads dir/manifest.json. Throws Error naming the file and the exemplar on bad content.
SampleManifest readManifest(const std::filesystem::path& dir);
/// Reads one sidecar (<photo>.json); paths in it are relative to `samples_dir`.
SampleManifest readSidecar(const std::filesystem::path& sidecar,
                           const std::filesystem::path& samples_dir);
/// Writes a manifest (or sidecar) as JSON via temp file + rename.
void writeManifest(const SampleManifest& m, const std::filesystem::path& file);

/// A ground-truth mask (CV_8UC1 0/255, region frame). Throws Error if missing or mis-sized.
cv::Mat readMask(const SampleManifest& m, const SampleExemplar& e, const std::string& file);
/// A ground-truth operator as CV_32FC1 0..1 (region frame).
cv::Mat readOperator(const SampleManifest& m, const SampleExemplar& e, const std::string& file);

}  // namespace realbrush::samples
