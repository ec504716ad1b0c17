// Typed records of the media library (DESIGN.md "Entities"). Plain values; the Library
// class reads and writes them. Coordinates are capture pixels unless stated otherwise.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace realbrush::db {

/// What an exemplar demonstrates (§3 factorization).
enum class Role { Shape, Smear, Smudge };
/// annotated: marks present, nothing derived yet; extracted: derived data present;
/// failed: extraction refused it, failure_reason says why; suspect: extracted, but its
/// quality figures are over a limit (suspect_reason says which): not painted with until
/// the person accepts it (Library::acceptExemplar), which makes it extracted.
enum class ExemplarState { Annotated, Extracted, Failed, Suspect };

const char* toString(Role r);
const char* toString(ExemplarState s);
Role roleFromString(const std::string& s);            ///< throws Error on unknown text
ExemplarState stateFromString(const std::string& s);  ///< throws Error on unknown text

struct Medium {
  std::int64_t id = 0;
  std::string name;          ///< unique in the file
  std::string description;
  std::string created_at;    ///< ISO 8601 UTC, filled by the library
};

struct RoleCounts {
  int annotated = 0, extracted = 0, failed = 0, suspect = 0;
  int total() const { return annotated + extracted + failed + suspect; }
};
struct MediumStats {
  int captures = 0;
  RoleCounts shape, smear, smudge;
};

/// White reference, flat field, sheet homography and scale (capture/ computes them).
struct Calibration {
  std::int64_t id = 0;
  std::string name;
  std::array<double, 3> white_rgb{1.0, 1.0, 1.0};  ///< paper white as linear RGB gains
  cv::Mat flat_field;                               ///< optional, CV_16UC1/3, gain * 32768
  std::optional<std::array<double, 9>> homography;  ///< row-major, capture -> rectified sheet
  cv::Size rectified_size;                          ///< size of the rectified sheet, px
  std::optional<double> px_per_mm;
  std::string params_json = "{}";                   ///< anything else, versioned by capture/
  std::string created_at;
};

/// One photograph as taken. `bytes` are the original file's bytes, never replaced.
struct Capture {
  std::int64_t id = 0;
  std::int64_t medium_id = 0;
  std::vector<std::uint8_t> bytes;
  std::string sha256;         ///< hex of bytes; filled on insert when empty
  std::string format;         ///< "jpeg", "png", "tiff", "raw"
  int width = 0, height = 0;  ///< as decoded (after EXIF orientation)
  std::string source;         ///< "file", "gphoto2", "v4l2", "fake", "samples"
  std::string camera_model, camera_serial, port;
  std::string taken_at;       ///< ISO 8601 when known
  std::string original_name;  ///< file name it came from
  std::optional<std::int64_t> calibration_id;
  std::string metadata_json = "{}";  ///< EXIF and camera properties
};

/// What a person (or a batch tool) marked on a capture. Masks are CV_8UC1, 0/255, the size
/// of `region`, optional (empty = suggest automatically). Polylines are in capture pixels.
struct Annotation {
  cv::Rect region;                             ///< the exemplar's part of the capture
  std::vector<cv::Point2f> spine;              ///< rough spine, start to end (foreground)
  std::vector<cv::Point2f> background_spine;   ///< smear/smudge: the background stroke
  cv::Mat mask;                                ///< shape: stroke mask override
  cv::Mat foreground_mask, background_mask;    ///< F and B overrides for pairs
  cv::Mat attenuation_mask;                    ///< user-given blending attenuation mask
  std::optional<double> mask_threshold;        ///< lightness threshold override, 0..100
  /// Smudge pairs: where the finger's trail ends, as pigment density over the background
  /// stroke's full density (extraction's ExtractParams::footprint_density when unset), 0.01..0.5.
  std::optional<double> footprint_density;
  std::optional<std::int64_t> before_capture_id;     ///< "before" photo of the background
  std::optional<std::array<double, 9>> before_alignment;  ///< before -> capture homography
  std::string extra_json = "{}";
};

struct Exemplar {
  std::int64_t id = 0;
  std::int64_t medium_id = 0;
  std::int64_t capture_id = 0;
  Role role = Role::Shape;
  std::string name;            ///< unique within the medium
  ExemplarState state = ExemplarState::Annotated;
  std::string failure_reason;  ///< set when state == Failed
  /// Set when extraction found the exemplar suspect: kept when the person accepts it
  /// (state Extracted, accepted true), cleared by the next extraction.
  std::string suspect_reason;
  bool accepted = false;       ///< a suspect exemplar the person accepted for painting
  Annotation annotation;
  std::string created_at;
};

/// One derived record: an image (8/16-bit, stored as PNG) and/or JSON, by name.
/// Names used by annotate/ and read by runtime/ are listed in runtime/exemplar_data.hpp.
struct Derived {
  std::string name;
  cv::Mat image;
  std::string json;
};

}  // namespace realbrush::db
