// The media library: one SQLite file holding media, captures, calibrations, exemplars,
// their annotations and everything extraction derives. Nothing outside db/ writes SQL.
//
// A library file may come from someone else: it is opened defensively and every failure
// becomes a realbrush::db::Error whose message names the file and the record.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/db/records.hpp"

namespace realbrush::db {

/// Every failure in db/: the message names the file and the record ("lib.rblib: exemplar 12
/// 'oil-03': derived 'uv': PNG is 40000x40000, over the 16384 px limit").
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Limits applied before any image blob is decoded (documented ranges; a library from someone
/// else cannot make us allocate more than this).
struct BlobLimits {
  std::int64_t max_blob_bytes = 256ll << 20;  ///< any single blob
  int max_image_side = 16384;                 ///< width or height of a decoded image
  std::int64_t max_image_pixels = 120'000'000;
  /// Decode work, checked from the header before decoding (a small file may ask for a lot):
  std::int64_t max_decoded_bytes = 512ll << 20;  ///< pixels x channels x bytes per sample
  int max_jpeg_scans = 64;                       ///< progressive JPEG scans (libjpeg decodes each)
  std::int64_t max_pixels_per_byte = 4096;       ///< JPEG: a blank 12 Mpx page is ~250 px/byte
  std::int64_t max_tile_bytes = 64ll << 20;      ///< one TIFF tile or strip, decoded
};

enum class OpenMode { ReadWrite, ReadOnly };

struct ImportOptions {
  bool allow_rename = false;   ///< on a name clash, import as "name (2)" instead of failing
};

/// Limits on stored text (enforced on write, refused on read naming the record).
inline constexpr std::size_t kMaxNameBytes = 200;          ///< medium and exemplar names
inline constexpr std::size_t kMaxReasonBytes = 16u << 10;  ///< failure/suspect reasons, descriptions
inline constexpr std::size_t kMaxTextJsonBytes = 4u << 20; ///< metadata, params, extra JSON, spines
inline constexpr std::size_t kMaxDerivedJsonBytes = 16u << 20;  ///< one derived record's JSON

/// Medium and exemplar names are single path components (tools write FOLDER/<medium>/<name>.png):
/// 1..200 bytes, no '/', '\\', NUL or other control characters, not "." or "..". Returns what is
/// wrong with `name`, or an empty string when it is fine.
std::string nameProblem(const std::string& name);
/// A stored name as one safe file-name component, for names written before nameProblem was
/// enforced: '/', '\\', '%', control characters as %XX; "", "." and ".." escaped.
std::string fileNameFor(const std::string& name);
/// Text safe to print on a terminal: control characters (ESC, CR, ...), DEL, C1 controls,
/// bidirectional overrides and bytes that are not well-formed UTF-8 as \xNN (each byte).
std::string printable(const std::string& text);

/// Schema version this build writes. Opening a newer file fails with a clear message.
int schemaVersion();

/// One open library file. A Library is used by one thread at a time (open one per thread;
/// several Library objects and processes may share a file: WAL, busy timeout 5 s).
class Library {
 public:
  /// Creates a new, empty library file (fails if it exists).
  static Library create(const std::filesystem::path& file);
  /// Opens an existing library, applying pending migrations (ReadWrite) one numbered step
  /// per transaction. ReadOnly never migrates and fails on an older schema.
  static Library open(const std::filesystem::path& file, OpenMode mode = OpenMode::ReadWrite,
                      BlobLimits limits = {});

  Library(Library&&) noexcept;
  Library& operator=(Library&&) noexcept;
  ~Library();

  const std::filesystem::path& file() const;
  int userVersion() const;
  /// The file's schema version when it was opened: below userVersion() when this open
  /// migrated it (read-write opens migrate older files, after a FILE.vN-backup copy).
  int openedVersion() const;

  /// Runs fn inside one transaction (BEGIN IMMEDIATE ... COMMIT, ROLLBACK on exception).
  /// Every mutating call below opens its own transaction unless already inside one, so a
  /// logical change made of several calls is wrapped here to commit atomically.
  void transaction(const std::function<void()>& fn);

  // --- media ---------------------------------------------------------------------------
  std::int64_t addMedium(const Medium& m);             ///< fails on a duplicate name
  std::optional<Medium> findMedium(const std::string& name) const;
  Medium medium(std::int64_t id) const;
  std::vector<Medium> media() const;
  void renameMedium(std::int64_t id, const std::string& new_name);
  void deleteMedium(std::int64_t id);                  ///< cascades to everything it owns
  MediumStats stats(std::int64_t medium_id) const;
  /// Stored bytes of one medium (what `rb-media info` reports).
  struct Sizes {
    std::int64_t capture_bytes = 0;     ///< original photo bytes
    std::int64_t annotation_bytes = 0;  ///< mask PNGs and polyline text
    std::int64_t derived_bytes = 0;     ///< derived images and JSON
    int derived_records = 0;
    int raw_captures = 0;               ///< captures db/ cannot decode (capture/ does)
  };
  Sizes sizes(std::int64_t medium_id) const;

  // --- calibrations ----------------------------------------------------------------------
  std::int64_t addCalibration(const Calibration& c);
  Calibration calibration(std::int64_t id) const;
  std::vector<Calibration> calibrations() const;

  // --- captures (original bytes, never replaced) ------------------------------------------
  std::int64_t addCapture(const Capture& c);           ///< fills sha256 if empty
  Capture capture(std::int64_t id, bool with_bytes = true) const;
  std::vector<Capture> captures(std::int64_t medium_id, bool with_bytes = false) const;
  /// A capture of this medium with these bytes (sha256), if any: duplicate detection.
  std::optional<std::int64_t> findCaptureBySha256(std::int64_t medium_id,
                                                  const std::string& sha256_hex) const;
  void setCaptureCalibration(std::int64_t capture_id, std::optional<std::int64_t> calibration_id);
  /// Decodes the capture's bytes (JPEG/PNG/TIFF via OpenCV) after checking the header's
  /// dimensions against the limits. RAW is decoded by capture/, not here.
  cv::Mat decodeCapture(std::int64_t capture_id) const;

  // --- exemplars and annotations ------------------------------------------------------------
  std::int64_t addExemplar(const Exemplar& e);         ///< with its annotation
  Exemplar exemplar(std::int64_t id) const;
  std::optional<Exemplar> findExemplar(std::int64_t medium_id, const std::string& name) const;
  std::vector<Exemplar> exemplars(std::int64_t medium_id,
                                  std::optional<Role> role = std::nullopt) const;
  /// The same listing, but a row that fails the read checks (an oversized text field, a mask
  /// that does not decode, a number out of range) is left out and its error, naming the
  /// exemplar, appended to `unreadable`: a medium with one bad row still lists the rest (the
  /// runtime paints with them and warns about that one). Errors reading the file still throw.
  std::vector<Exemplar> exemplars(std::int64_t medium_id, std::optional<Role> role,
                                  std::vector<std::string>& unreadable) const;
  /// Ids of the exemplars made from this capture (cheap: reads no annotation).
  std::vector<std::int64_t> exemplarIdsOfCapture(std::int64_t capture_id) const;
  /// Replaces the exemplar's marks, in one transaction with: its derived data is dropped and
  /// its state goes back to annotated (it is extracted again from the new marks).
  void updateAnnotation(std::int64_t exemplar_id, const Annotation& a);
  void deleteExemplar(std::int64_t exemplar_id);

  // --- derived data (what extraction produces; replaced wholesale on re-extraction) --------
  /// Replaces all derived records of the exemplar and sets its state, in one transaction.
  /// failure_reason is the reason of a Failed or a Suspect state (required for both).
  void replaceDerived(std::int64_t exemplar_id, const std::vector<Derived>& items,
                      ExemplarState state, const std::string& failure_reason = {});
  /// A suspect exemplar accepted by the person: state Extracted (painted with), its
  /// suspect_reason kept, accepted set; until the next extraction. Throws when it is not suspect.
  void acceptExemplar(std::int64_t exemplar_id);
  /// Marks the exemplar failed with a reason and deletes its derived data (one transaction).
  void markFailed(std::int64_t exemplar_id, const std::string& reason);
  std::vector<Derived> derived(std::int64_t exemplar_id) const;
  std::optional<Derived> derived(std::int64_t exemplar_id, const std::string& name) const;
  /// Decodes a derived image blob after checking its header against the limits.
  cv::Mat derivedImage(std::int64_t exemplar_id, const std::string& name) const;
  /// SHA-256 (hex) over the exemplar's derived records `names` as stored (name, image bytes,
  /// JSON text, in the order given; a missing record counts as missing; empty: every record,
  /// by name), read without decoding: the key of a cache of anything computed from them.
  std::string derivedDigest(std::int64_t exemplar_id, const std::vector<std::string>& names) const;

  // --- whole-file operations --------------------------------------------------------------
  /// Copies one medium (with its captures, calibrations, exemplars, derived data) into a
  /// new standalone file.
  void exportMedium(std::int64_t medium_id, const std::filesystem::path& dest) const;
  // Defined at namespace scope: GCC rejects a nested struct with member initializers as a
  // default argument inside its own class. Library::ImportOptions still names it.
  using ImportOptions = db::ImportOptions;
  /// Merges every medium of another library file into this one (one transaction).
  std::vector<std::int64_t> importFrom(const std::filesystem::path& other, ImportOptions o = {});
  /// PRAGMA integrity_check plus: every image blob's header is within limits and decodes.
  /// Returns human-readable problems; empty means healthy. progress(done, total) optional.
  std::vector<std::string> check(const std::function<void(int, int)>& progress = {}) const;

 private:
  struct Impl;
  explicit Library(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// --- image blob codec (lossless PNG, 8 or 16 bit, 1/3/4 channels) --------------------------
/// Encodes an 8-bit or 16-bit image as PNG. Throws Error on other depths.
std::vector<std::uint8_t> encodePng(const cv::Mat& image);
/// Reads a PNG/JPEG/TIFF header's width and height without decoding; nullopt if unknown.
struct ImageHeader { int width = 0; int height = 0; std::string format; };
std::optional<ImageHeader> peekImageHeader(const std::vector<std::uint8_t>& bytes);
/// Checks the decode work the header asks for (BlobLimits: decoded bytes, JPEG scans and
/// pixels per file byte, TIFF tile size) and, for a JPEG, that libjpeg reads its whole entropy
/// data without a warning (a JPEG cut short with an end marker appended decodes grey without an
/// error otherwise). Throws Error naming `what`. decodeImage runs it; capture/ runs it on import.
void checkDecodeWork(const std::vector<std::uint8_t>& bytes, const BlobLimits& limits, const std::string& what);
/// Checks size and header against limits, then decodes (IMREAD_UNCHANGED). `what` names the
/// record in error messages.
cv::Mat decodeImage(const std::vector<std::uint8_t>& bytes, const BlobLimits& limits,
                    const std::string& what);

}  // namespace realbrush::db
