// Media, calibrations and captures.
#include <algorithm>
#include <cctype>
#include <cmath>

#include <opencv2/imgcodecs.hpp>
#include <openssl/evp.h>

#include "image_codec.hpp"
#include "json_fields.hpp"
#include "library_impl.hpp"

namespace realbrush::db {

using detail::Statement;

std::string detail::sha256Hex(const std::vector<std::uint8_t>& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw Error("SHA-256 failed");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < n; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

namespace {
using detail::sha256Hex;

void checkName(const std::string& name, const std::string& what) {
  if (std::string p = nameProblem(name); !p.empty()) throw Error(what + ": " + p);
}

void checkText(const std::string& text, std::size_t cap, const std::string& what) {
  if (text.size() > cap)
    throw Error(what + ": " + std::to_string(text.size()) + " bytes, over the " + std::to_string(cap) + " byte limit");
}

bool validFormat(const std::string& f) {
  return f == "jpeg" || f == "png" || f == "tiff" || f == "raw";
}

}  // namespace

std::string detail::LibraryState::mediumLabel(std::int64_t id) const {
  auto s = stmt("SELECT name FROM media WHERE id = ?", "medium " + std::to_string(id));
  s.bind(1, id);
  if (s.step()) return "medium " + std::to_string(id) + " '" + s.text(0) + "'";
  return "medium " + std::to_string(id);
}

// --- media -----------------------------------------------------------------------------

std::int64_t Library::addMedium(const Medium& m) {
  std::string what = "medium '" + m.name + "'";
  checkName(m.name, impl_->ctx(what));
  checkText(m.description, kMaxReasonBytes, impl_->ctx(what + ": description"));
  auto t = impl_->txn(what);
  if (findMedium(m.name)) impl_->fail(what, "a medium of that name already exists");
  auto s = impl_->stmt("INSERT INTO media (name, description, created_at) VALUES (?, ?, ?)", what);
  s.bind(1, m.name).bind(2, m.description).bind(3, m.created_at.empty() ? nowUtc() : m.created_at);
  s.run();
  std::int64_t id = sqlite3_last_insert_rowid(impl_->conn.get());
  t.commit();
  return id;
}

namespace {
Medium readMedium(const Statement& s, const detail::LibraryState& impl) {
  Medium m;
  m.id = s.int64(0);
  detail::checkColumnSize(s, 2, kMaxReasonBytes, impl.ctx("medium " + std::to_string(m.id) + ": description"));
  m.name = s.text(1);
  m.description = s.text(2);
  m.created_at = s.text(3);
  return m;
}
}  // namespace

std::optional<Medium> Library::findMedium(const std::string& name) const {
  auto s = impl_->stmt("SELECT id, name, description, created_at FROM media WHERE name = ?",
                       "medium '" + name + "'");
  s.bind(1, name);
  if (!s.step()) return std::nullopt;
  return readMedium(s, *impl_);
}

Medium Library::medium(std::int64_t id) const {
  std::string what = "medium " + std::to_string(id);
  auto s = impl_->stmt("SELECT id, name, description, created_at FROM media WHERE id = ?", what);
  s.bind(1, id);
  if (!s.step()) impl_->fail(what, "no such medium");
  return readMedium(s, *impl_);
}

std::vector<Medium> Library::media() const {
  auto s = impl_->stmt("SELECT id, name, description, created_at FROM media ORDER BY name", "media");
  std::vector<Medium> out;
  while (s.step()) out.push_back(readMedium(s, *impl_));
  return out;
}

void Library::renameMedium(std::int64_t id, const std::string& new_name) {
  std::string what = impl_->mediumLabel(id);
  checkName(new_name, impl_->ctx(what + ": new name '" + new_name + "'"));
  auto t = impl_->txn(what);
  medium(id);  // throws "no such medium"
  if (auto other = findMedium(new_name); other && other->id != id)
    impl_->fail(what, "cannot rename to '" + new_name + "': a medium of that name already exists");
  auto s = impl_->stmt("UPDATE media SET name = ? WHERE id = ?", what);
  s.bind(1, new_name).bind(2, id).run();
  t.commit();
}

void Library::deleteMedium(std::int64_t id) {
  std::string what = impl_->mediumLabel(id);
  auto t = impl_->txn(what);
  medium(id);
  // Foreign keys cascade to captures, exemplars, annotations and derived records.
  impl_->stmt("DELETE FROM media WHERE id = ?", what).bind(1, id).run();
  t.commit();
}

MediumStats Library::stats(std::int64_t medium_id) const {
  std::string what = impl_->mediumLabel(medium_id);
  medium(medium_id);
  MediumStats st;
  auto c = impl_->stmt("SELECT count(*) FROM captures WHERE medium_id = ?", what);
  c.bind(1, medium_id);
  if (c.step()) st.captures = c.int32(0);
  auto s = impl_->stmt(
      "SELECT role, CASE WHEN state = 'extracted' AND suspect_reason <> '' AND accepted = 0 THEN 'suspect' "
      "ELSE state END AS st, count(*) FROM exemplars WHERE medium_id = ? GROUP BY role, st", what);
  s.bind(1, medium_id);
  while (s.step()) {
    RoleCounts* rc = nullptr;
    std::string role = s.text(0), state = s.text(1);
    try {
      switch (roleFromString(role)) {
        case Role::Shape: rc = &st.shape; break;
        case Role::Smear: rc = &st.smear; break;
        case Role::Smudge: rc = &st.smudge; break;
      }
      int n = s.int32(2);
      switch (stateFromString(state)) {
        case ExemplarState::Annotated: rc->annotated += n; break;
        case ExemplarState::Extracted: rc->extracted += n; break;
        case ExemplarState::Failed: rc->failed += n; break;
        case ExemplarState::Suspect: rc->suspect += n; break;
      }
    } catch (const Error& e) {
      impl_->fail(what, e.what());
    }
  }
  return st;
}

Library::Sizes Library::sizes(std::int64_t medium_id) const {
  std::string what = impl_->mediumLabel(medium_id);
  medium(medium_id);
  Sizes z;
  auto c = impl_->stmt("SELECT coalesce(sum(length(bytes)), 0), coalesce(sum(format = 'raw'), 0) "
                       "FROM captures WHERE medium_id = ?", what);
  c.bind(1, medium_id);
  if (c.step()) {
    z.capture_bytes = c.int64(0);
    z.raw_captures = c.int32(1);
  }
  auto a = impl_->stmt(
      "SELECT coalesce(sum(coalesce(length(a.mask), 0) + coalesce(length(a.foreground_mask), 0) + "
      "coalesce(length(a.background_mask), 0) + coalesce(length(a.attenuation_mask), 0) + "
      "length(a.spine) + length(a.background_spine)), 0) "
      "FROM annotations a JOIN exemplars e ON e.id = a.exemplar_id WHERE e.medium_id = ?", what);
  a.bind(1, medium_id);
  if (a.step()) z.annotation_bytes = a.int64(0);
  auto d = impl_->stmt(
      "SELECT count(*), coalesce(sum(coalesce(length(d.image), 0) + coalesce(length(d.json), 0)), 0) "
      "FROM derived d JOIN exemplars e ON e.id = d.exemplar_id WHERE e.medium_id = ?", what);
  d.bind(1, medium_id);
  if (d.step()) {
    z.derived_records = d.int32(0);
    z.derived_bytes = d.int64(1);
  }
  return z;
}

// --- calibrations ------------------------------------------------------------------------

std::int64_t Library::addCalibration(const Calibration& c) {
  std::string what = "calibration '" + c.name + "'";
  std::string full = impl_->ctx(what);
  for (double g : c.white_rgb)
    if (!std::isfinite(g) || g <= 0) throw Error(full + ": white_rgb gains must be finite and > 0");
  if (c.rectified_size.width < 0 || c.rectified_size.height < 0)
    throw Error(full + ": rectified_size is negative");
  if (c.px_per_mm && !(std::isfinite(*c.px_per_mm) && *c.px_per_mm > 0))
    throw Error(full + ": px_per_mm must be finite and > 0");
  checkText(c.name, kMaxReasonBytes, full + ": name");
  checkText(c.params_json, kMaxTextJsonBytes, full + ": params_json");
  detail::checkJsonObject(c.params_json, full + ": params_json");
  std::vector<std::uint8_t> flat;
  if (!c.flat_field.empty()) {
    if (c.flat_field.depth() != CV_16U || (c.flat_field.channels() != 1 && c.flat_field.channels() != 3))
      throw Error(full + ": flat_field must be CV_16UC1 or CV_16UC3");
    flat = encodePng(c.flat_field);
  }
  std::optional<std::string> hom;
  if (c.homography) {
    try {
      hom = detail::matrix9ToJson(*c.homography);
    } catch (const Error& e) {
      throw Error(full + ": homography: " + e.what());
    }
  }
  auto t = impl_->txn(what);
  auto s = impl_->stmt(
      "INSERT INTO calibrations (name, white_r, white_g, white_b, flat_field, homography, "
      "rectified_w, rectified_h, px_per_mm, params_json, created_at) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", what);
  s.bind(1, c.name).bind(2, c.white_rgb[0]).bind(3, c.white_rgb[1]).bind(4, c.white_rgb[2]);
  s.bindBlob(5, flat).bind(6, hom).bind(7, c.rectified_size.width).bind(8, c.rectified_size.height);
  s.bind(9, c.px_per_mm).bind(10, c.params_json).bind(11, c.created_at.empty() ? nowUtc() : c.created_at);
  s.run();
  std::int64_t id = sqlite3_last_insert_rowid(impl_->conn.get());
  t.commit();
  return id;
}

namespace {
constexpr const char* kCalibrationColumns =
    "SELECT id, name, white_r, white_g, white_b, flat_field, homography, rectified_w, "
    "rectified_h, px_per_mm, params_json, created_at FROM calibrations ";

Calibration readCalibration(const Statement& s, const detail::LibraryState& impl) {
  Calibration c;
  c.id = s.int64(0);
  c.name = s.text(1);
  std::string what = impl.ctx("calibration " + std::to_string(c.id) + " '" + c.name + "'");
  c.white_rgb = {s.real(2), s.real(3), s.real(4)};
  for (double g : c.white_rgb)
    if (!std::isfinite(g) || g <= 0) throw Error(what + ": stored white_rgb gain " + std::to_string(g) + " is not finite and > 0");
  detail::checkColumnSize(s, 6, kMaxTextJsonBytes, what + ": homography");
  detail::checkColumnSize(s, 10, kMaxTextJsonBytes, what + ": params_json");
  if (!s.isNull(5)) {
    c.flat_field = decodeImage(s.blob(5), impl.limits, what + ": flat_field");
    if (c.flat_field.depth() != CV_16U) throw Error(what + ": flat_field is not 16-bit");
  }
  if (!s.isNull(6)) c.homography = detail::matrix9FromJson(s.text(6), what + ": homography");
  c.rectified_size = {s.int32(7), s.int32(8)};
  c.px_per_mm = s.optReal(9);
  if (c.rectified_size.width < 0 || c.rectified_size.height < 0) throw Error(what + ": stored rectified_size is negative");
  if (c.px_per_mm && !(std::isfinite(*c.px_per_mm) && *c.px_per_mm > 0))
    throw Error(what + ": stored px_per_mm " + std::to_string(*c.px_per_mm) + " is not finite and > 0");
  c.params_json = s.text(10);
  c.created_at = s.text(11);
  return c;
}
}  // namespace

Calibration Library::calibration(std::int64_t id) const {
  std::string what = "calibration " + std::to_string(id);
  auto s = impl_->stmt(std::string(kCalibrationColumns) + "WHERE id = ?", what);
  s.bind(1, id);
  if (!s.step()) impl_->fail(what, "no such calibration");
  return readCalibration(s, *impl_);
}

std::vector<Calibration> Library::calibrations() const {
  auto s = impl_->stmt(std::string(kCalibrationColumns) + "ORDER BY id", "calibrations");
  std::vector<Calibration> out;
  while (s.step()) out.push_back(readCalibration(s, *impl_));
  return out;
}

// --- captures ------------------------------------------------------------------------------

std::int64_t Library::addCapture(const Capture& c) {
  std::string what = "capture '" + c.original_name + "'";
  std::string full = impl_->ctx(what);
  if (c.bytes.empty()) throw Error(full + ": no bytes");
  if (static_cast<std::int64_t>(c.bytes.size()) > impl_->limits.max_blob_bytes)
    throw Error(full + ": " + std::to_string(c.bytes.size()) + " bytes, over the " +
                std::to_string(impl_->limits.max_blob_bytes) + " byte limit");
  if (!validFormat(c.format))
    throw Error(full + ": unknown format '" + c.format + "' (expected jpeg, png, tiff or raw)");
  if (c.width < 0 || c.height < 0) throw Error(full + ": negative width or height");
  checkText(c.metadata_json, kMaxTextJsonBytes, full + ": metadata_json");
  for (const std::string* f : {&c.source, &c.camera_model, &c.camera_serial, &c.port, &c.taken_at, &c.original_name})
    checkText(*f, kMaxReasonBytes, full + ": text field");
  detail::checkJsonObject(c.metadata_json, full + ": metadata_json");
  std::string sha = sha256Hex(c.bytes);
  if (!c.sha256.empty()) {
    std::string given = c.sha256;
    std::transform(given.begin(), given.end(), given.begin(), [](unsigned char ch) { return std::tolower(ch); });
    if (given != sha) throw Error(full + ": sha256 " + c.sha256 + " does not match its bytes (" + sha + ")");
  }
  auto t = impl_->txn(what);
  std::string medium_label = impl_->mediumLabel(c.medium_id);
  if (medium_label == "medium " + std::to_string(c.medium_id))
    impl_->fail(what, "medium " + std::to_string(c.medium_id) + " does not exist");
  if (auto dup = findCaptureBySha256(c.medium_id, sha))
    impl_->fail(what, "same bytes as capture " + std::to_string(*dup) + " of " + medium_label);
  if (c.calibration_id) calibration(*c.calibration_id);  // throws "no such calibration"
  auto s = impl_->stmt(
      "INSERT INTO captures (medium_id, bytes, sha256, format, width, height, source, "
      "camera_model, camera_serial, port, taken_at, original_name, calibration_id, metadata_json) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", what);
  s.bind(1, c.medium_id).bindBlob(2, c.bytes).bind(3, sha).bind(4, c.format).bind(5, c.width);
  s.bind(6, c.height).bind(7, c.source).bind(8, c.camera_model).bind(9, c.camera_serial);
  s.bind(10, c.port).bind(11, c.taken_at).bind(12, c.original_name).bind(13, c.calibration_id);
  s.bind(14, c.metadata_json);
  s.run();
  std::int64_t id = sqlite3_last_insert_rowid(impl_->conn.get());
  t.commit();
  return id;
}

namespace {
std::string captureColumns(bool with_bytes) {
  return std::string("SELECT id, medium_id, ") + (with_bytes ? "bytes" : "NULL") +
         ", sha256, format, width, height, source, camera_model, camera_serial, port, taken_at, "
         "original_name, calibration_id, metadata_json, length(bytes) FROM captures ";
}

Capture readCapture(const Statement& s, const detail::LibraryState& impl, bool with_bytes) {
  Capture c;
  c.id = s.int64(0);
  c.medium_id = s.int64(1);
  c.sha256 = s.text(3);
  c.format = s.text(4);
  const std::string what = impl.ctx("capture " + std::to_string(c.id));
  c.width = s.int32(5);
  c.height = s.int32(6);
  if (c.width < 0 || c.height < 0) throw Error(what + ": stored width or height is negative");
  for (int col = 7; col <= 12; ++col) detail::checkColumnSize(s, col, kMaxReasonBytes, what + ": text field");
  detail::checkColumnSize(s, 14, kMaxTextJsonBytes, what + ": metadata_json");
  c.source = s.text(7);
  c.camera_model = s.text(8);
  c.camera_serial = s.text(9);
  c.port = s.text(10);
  c.taken_at = s.text(11);
  c.original_name = s.text(12);
  c.calibration_id = s.optInt64(13);
  c.metadata_json = s.text(14);
  if (with_bytes) {
    std::int64_t n = s.int64(15);
    if (n > impl.limits.max_blob_bytes)
      throw Error(impl.ctx("capture " + std::to_string(c.id) + " '" + c.original_name + "'") +
                  ": " + std::to_string(n) + " bytes, over the " +
                  std::to_string(impl.limits.max_blob_bytes) + " byte limit");
    c.bytes = s.blob(2);
  }
  return c;
}
}  // namespace

Capture Library::capture(std::int64_t id, bool with_bytes) const {
  std::string what = "capture " + std::to_string(id);
  auto s = impl_->stmt(captureColumns(with_bytes) + "WHERE id = ?", what);
  s.bind(1, id);
  if (!s.step()) impl_->fail(what, "no such capture");
  return readCapture(s, *impl_, with_bytes);
}

std::vector<Capture> Library::captures(std::int64_t medium_id, bool with_bytes) const {
  auto s = impl_->stmt(captureColumns(with_bytes) + "WHERE medium_id = ? ORDER BY id",
                       impl_->mediumLabel(medium_id) + ": captures");
  s.bind(1, medium_id);
  std::vector<Capture> out;
  while (s.step()) out.push_back(readCapture(s, *impl_, with_bytes));
  return out;
}

std::optional<std::int64_t> Library::findCaptureBySha256(std::int64_t medium_id,
                                                         const std::string& sha256_hex) const {
  auto s = impl_->stmt("SELECT id FROM captures WHERE medium_id = ? AND sha256 = ?",
                       "capture with sha256 " + sha256_hex);
  s.bind(1, medium_id).bind(2, sha256_hex);
  if (!s.step()) return std::nullopt;
  return s.int64(0);
}

void Library::setCaptureCalibration(std::int64_t capture_id, std::optional<std::int64_t> calibration_id) {
  std::string what = "capture " + std::to_string(capture_id);
  auto t = impl_->txn(what);
  capture(capture_id, false);
  if (calibration_id) calibration(*calibration_id);
  impl_->stmt("UPDATE captures SET calibration_id = ? WHERE id = ?", what)
      .bind(1, calibration_id).bind(2, capture_id).run();
  t.commit();
}

cv::Mat Library::decodeCapture(std::int64_t capture_id) const {
  Capture c = capture(capture_id, true);
  std::string what = impl_->ctx("capture " + std::to_string(c.id) + " '" + c.original_name + "'");
  if (c.format == "raw") throw Error(what + ": RAW captures are decoded by capture/, not db/");
  // Colour with EXIF orientation applied, keeping 16-bit TIFF/PNG depth.
  return decodeImage(c.bytes, impl_->limits, what, cv::IMREAD_COLOR | cv::IMREAD_ANYDEPTH);
}

}  // namespace realbrush::db
