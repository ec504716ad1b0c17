// Photos into a library: JPEG, PNG, TIFF (8/16-bit) and camera RAW (libraw), EXIF orientation
// applied, camera metadata kept, duplicates (same bytes) skipped. Every file's header is read
// and checked against the limits before any pixel buffer is allocated.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/capture/camera.hpp"
#include "realbrush/db/library.hpp"

namespace realbrush::capture {

/// A photo that cannot be imported; the message names the file and what is wrong.
class ImportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Documented ranges: a 120 MP, 16384 px-per-side photo is the most we decode.
struct DecodeLimits {
  int max_side = 16384;
  std::int64_t max_pixels = 120'000'000;
  std::int64_t max_file_bytes = 512ll << 20;
};

/// What the header says, read without decoding pixels.
struct PhotoHeader {
  std::string format;           ///< "jpeg", "png", "tiff", "raw"
  int stored_width = 0, stored_height = 0;
  int orientation = 1;          ///< EXIF orientation 1..8 (RAW: from libraw's flip)
  int bits_per_sample = 8;
  int width = 0, height = 0;    ///< as displayed, after orientation
  std::string camera_make, camera_model, camera_serial;
  std::string taken_at;         ///< from EXIF DateTimeOriginal when present
  std::string metadata_json = "{}";  ///< make, model, exposure, f-number, ISO, lens...
};

/// Reads and checks the header (format, dimensions against limits, TIFF tag sanity).
/// Throws ImportError("<name>: ...").
PhotoHeader readPhotoHeader(const std::vector<std::uint8_t>& bytes, const std::string& name,
                            const DecodeLimits& limits = {});

/// Decodes to BGR, CV_8UC3 or CV_16UC3 (16-bit TIFF/PNG, RAW), orientation applied.
/// Checks the header first. Throws ImportError naming `name`.
cv::Mat decodePhoto(const std::vector<std::uint8_t>& bytes, const std::string& name,
                    const DecodeLimits& limits = {});

/// Decodes a stored capture's original bytes (any format, RAW included).
cv::Mat decodeCapture(const db::Library& lib, std::int64_t capture_id, const DecodeLimits& limits = {});

/// How paint and ground differ in a photo: dark strokes on light paper (scans, most photos) or
/// light paint on a dark ground (inverted texture photos). Recorded with each capture at import
/// (metadata "polarity", detected unless declared) and used by split.
enum class Polarity { Auto, DarkOnLight, LightOnDark };
Polarity polarityFromString(const std::string& s);  ///< "auto", "dark-on-light", "light-on-dark"; throws otherwise
std::string toString(Polarity p);
/// The ground is what the photo's border shows (strokes lie inside it): light-on-dark when the
/// median lightness of the outer twentieth is below 40% of the range, unless the bright part
/// is a sheet of paper on a dark table (it fills its bounding quadrilateral).
Polarity detectPolarity(const cv::Mat& image);

struct ImportOptions {
  DecodeLimits limits;
  /// Declared polarity; Auto detects it. Either way it is stored in the capture's metadata.
  Polarity polarity = Polarity::Auto;
  /// Called after each file: done (1-based), total, the file.
  std::function<void(int, int, const std::filesystem::path&)> progress;
  /// Run inside the transaction that adds each new capture (its whole-frame exemplar, its
  /// calibration): the photo and what it asked for are committed together or not at all.
  std::function<void(std::int64_t capture_id)> with_capture;
  /// Recorded in each new capture's metadata as "exemplar_role" (rb-media check then finds a
  /// capture left without the exemplar it was imported for).
  std::string exemplar_role;
};

struct ImportOutcome {
  enum class Status { Imported, Duplicate, Failed };
  Status status = Status::Failed;
  std::filesystem::path file;
  std::optional<std::int64_t> capture_id;  ///< new capture, or the existing one for a duplicate
  std::string message;                     ///< what the user reads
};

/// Files to import: each folder expands to its image files (by extension) in name order.
std::vector<std::filesystem::path> expandImportPaths(const std::vector<std::filesystem::path>& paths);

/// Imports one file as a capture of the medium (source "file"). Never throws for a bad
/// file: the outcome says Failed and the library is unchanged.
ImportOutcome importFile(db::Library& lib, std::int64_t medium_id, const std::filesystem::path& file,
                         const ImportOptions& options = {});
/// Imports files and folders, one capture per photo, each in its own transaction.
std::vector<ImportOutcome> importFiles(db::Library& lib, std::int64_t medium_id,
                                       const std::vector<std::filesystem::path>& paths,
                                       const ImportOptions& options = {});

/// Stores a photo a camera delivered: header checked, duplicate skipped, metadata merged
/// (header EXIF plus the device's properties). Throws ImportError for an undecodable photo.
ImportOutcome storePhoto(db::Library& lib, std::int64_t medium_id, const Photo& photo,
                         const DecodeLimits& limits = {}, Polarity polarity = Polarity::Auto);
/// The same with every import option (with_capture runs in the capture's transaction). A
/// photo another process stored a moment before is a Duplicate, not a failure.
ImportOutcome storePhoto(db::Library& lib, std::int64_t medium_id, const Photo& photo, const ImportOptions& options);

/// "[#####.....]  12/40  name" on one line, redrawn in place (for stderr).
void drawProgressBar(std::ostream& out, int done, int total, const std::string& label);

/// SHA-256 of bytes, lowercase hex (matches db/'s capture sha256).
std::string sha256Hex(const std::vector<std::uint8_t>& bytes);

}  // namespace realbrush::capture
