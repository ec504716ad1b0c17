// Exemplars, their annotations, and the derived records extraction writes.
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "image_codec.hpp"
#include "json_fields.hpp"
#include "library_impl.hpp"

namespace realbrush::db {

using detail::Statement;

std::string detail::LibraryState::exemplarLabel(std::int64_t id) const {
  auto s = stmt("SELECT name FROM exemplars WHERE id = ?", "exemplar " + std::to_string(id));
  s.bind(1, id);
  if (s.step()) return "exemplar " + std::to_string(id) + " '" + s.text(0) + "'";
  return "exemplar " + std::to_string(id);
}

namespace {

/// Annotation columns ready to bind, validated against the contract in records.hpp.
struct AnnotationRow {
  std::string spine, background_spine;
  std::vector<std::uint8_t> mask, fg, bg, att;
  std::optional<std::string> before_alignment;
};

std::vector<std::uint8_t> encodeMask(const cv::Mat& m, const cv::Rect& region, const std::string& what) {
  if (m.empty()) return {};
  if (m.type() != CV_8UC1) throw Error(what + ": must be CV_8UC1");
  if (m.size() != region.size())
    throw Error(what + ": is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                " but the region is " + std::to_string(region.width) + "x" + std::to_string(region.height));
  return encodePng(m);
}

AnnotationRow prepareAnnotation(const Annotation& a, const std::string& what) {
  if (a.region.width < 0 || a.region.height < 0) throw Error(what + ": region has a negative size");
  if (a.mask_threshold && !(std::isfinite(*a.mask_threshold) && *a.mask_threshold >= 0 && *a.mask_threshold <= 100))
    throw Error(what + ": mask_threshold must be within 0..100");
  if (a.footprint_density &&
      !(std::isfinite(*a.footprint_density) && *a.footprint_density >= 0.01 && *a.footprint_density <= 0.5))
    throw Error(what + ": footprint_density must be within 0.01..0.5");
  detail::checkTextSize(a.extra_json, kMaxTextJsonBytes, what + ": extra_json");
  detail::checkJsonObject(a.extra_json, what + ": extra_json");
  AnnotationRow r;
  try {
    r.spine = detail::polylineToJson(a.spine);
    r.background_spine = detail::polylineToJson(a.background_spine);
    if (a.before_alignment) r.before_alignment = detail::matrix9ToJson(*a.before_alignment);
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
  detail::checkTextSize(r.spine, kMaxTextJsonBytes, what + ": spine");
  detail::checkTextSize(r.background_spine, kMaxTextJsonBytes, what + ": background_spine");
  r.mask = encodeMask(a.mask, a.region, what + ": mask");
  r.fg = encodeMask(a.foreground_mask, a.region, what + ": foreground_mask");
  r.bg = encodeMask(a.background_mask, a.region, what + ": background_mask");
  r.att = encodeMask(a.attenuation_mask, a.region, what + ": attenuation_mask");
  return r;
}

void bindAnnotation(Statement& s, int first, const Annotation& a, const AnnotationRow& r) {
  s.bind(first, a.region.x).bind(first + 1, a.region.y).bind(first + 2, a.region.width);
  s.bind(first + 3, a.region.height).bind(first + 4, r.spine).bind(first + 5, r.background_spine);
  s.bindBlob(first + 6, r.mask).bindBlob(first + 7, r.fg).bindBlob(first + 8, r.bg);
  s.bindBlob(first + 9, r.att).bind(first + 10, a.mask_threshold).bind(first + 11, a.before_capture_id);
  s.bind(first + 12, r.before_alignment).bind(first + 13, a.extra_json).bind(first + 14, a.footprint_density);
}

constexpr const char* kExemplarSelect =
    "SELECT e.id, e.medium_id, e.capture_id, e.role, e.name, e.state, e.failure_reason, "
    "e.created_at, a.exemplar_id, a.region_x, a.region_y, a.region_w, a.region_h, a.spine, "
    "a.background_spine, a.mask, a.foreground_mask, a.background_mask, a.attenuation_mask, "
    "a.mask_threshold, a.before_capture_id, a.before_alignment, a.extra_json, a.footprint_density, "
    "e.suspect_reason, e.accepted "
    "FROM exemplars e LEFT JOIN annotations a ON a.exemplar_id = e.id ";

cv::Mat decodeMask(const Statement& s, int col, const cv::Rect& region, const BlobLimits& limits,
                   const std::string& what) {
  if (s.isNull(col)) return {};
  cv::Mat m = decodeImage(s.blob(col), limits, what);
  if (m.type() != CV_8UC1) throw Error(what + ": is not an 8-bit single-channel mask");
  if (m.size() != region.size()) throw Error(what + ": size differs from the annotation region");
  return m;
}

Exemplar readExemplar(const Statement& s, const detail::LibraryState& impl) {
  Exemplar e;
  e.id = s.int64(0);
  e.medium_id = s.int64(1);
  e.capture_id = s.int64(2);
  e.name = s.text(4);
  std::string what = impl.ctx("exemplar " + std::to_string(e.id) + " '" + e.name + "'");
  try {
    e.role = roleFromString(s.text(3));
    e.state = stateFromString(s.text(5));
  } catch (const Error& err) {
    throw Error(what + ": " + err.what());
  }
  detail::checkColumnSize(s, 6, kMaxReasonBytes, what + ": failure_reason");
  detail::checkColumnSize(s, 24, kMaxReasonBytes, what + ": suspect_reason");
  e.failure_reason = s.text(6);
  e.suspect_reason = s.text(24);
  e.accepted = s.int64(25) != 0;
  // Stored as 'extracted' plus a reason (migration 0004); unaccepted, that is suspect.
  if (e.state == ExemplarState::Suspect) throw Error(what + ": state 'suspect' is not stored in the state column");
  if (e.state == ExemplarState::Extracted && !e.suspect_reason.empty() && !e.accepted) e.state = ExemplarState::Suspect;
  e.created_at = s.text(7);
  if (s.isNull(8)) throw Error(what + ": has no annotation row");
  Annotation& a = e.annotation;
  a.region = cv::Rect(s.int32(9), s.int32(10), s.int32(11), s.int32(12));
  if (a.region.width < 0 || a.region.height < 0) throw Error(what + ": region has a negative size");
  detail::checkColumnSize(s, 13, kMaxTextJsonBytes, what + ": spine");
  detail::checkColumnSize(s, 14, kMaxTextJsonBytes, what + ": background_spine");
  detail::checkColumnSize(s, 21, kMaxTextJsonBytes, what + ": before_alignment");
  detail::checkColumnSize(s, 22, kMaxTextJsonBytes, what + ": extra_json");
  a.spine = detail::polylineFromJson(s.text(13), what + ": spine");
  a.background_spine = detail::polylineFromJson(s.text(14), what + ": background_spine");
  a.mask = decodeMask(s, 15, a.region, impl.limits, what + ": mask");
  a.foreground_mask = decodeMask(s, 16, a.region, impl.limits, what + ": foreground_mask");
  a.background_mask = decodeMask(s, 17, a.region, impl.limits, what + ": background_mask");
  a.attenuation_mask = decodeMask(s, 18, a.region, impl.limits, what + ": attenuation_mask");
  a.mask_threshold = s.optReal(19);
  if (a.mask_threshold && !(std::isfinite(*a.mask_threshold) && *a.mask_threshold >= 0 && *a.mask_threshold <= 100))
    throw Error(what + ": stored mask_threshold " + std::to_string(*a.mask_threshold) + " is not within 0..100");
  a.before_capture_id = s.optInt64(20);
  if (!s.isNull(21)) a.before_alignment = detail::matrix9FromJson(s.text(21), what + ": before_alignment");
  a.extra_json = s.text(22);
  a.footprint_density = s.optReal(23);
  if (a.footprint_density &&
      !(std::isfinite(*a.footprint_density) && *a.footprint_density >= 0.01 && *a.footprint_density <= 0.5))
    throw Error(what + ": stored footprint_density " + std::to_string(*a.footprint_density) + " is not within 0.01..0.5");
  return e;
}

}  // namespace

namespace {
/// The capture exists and belongs to the medium (a relation the schema cannot express).
void checkCaptureOf(const Library& lib, const detail::LibraryState& impl, std::int64_t capture_id,
                    std::int64_t medium_id, const std::string& what, const char* role) {
  Capture c;
  try {
    c = lib.capture(capture_id, false);
  } catch (const Error&) {
    impl.fail(what, std::string(role) + " " + std::to_string(capture_id) + " does not exist");
  }
  if (c.medium_id != medium_id)
    impl.fail(what, std::string(role) + " " + std::to_string(capture_id) + " belongs to " +
                        impl.mediumLabel(c.medium_id) + ", not " + impl.mediumLabel(medium_id));
}
}  // namespace

std::int64_t Library::addExemplar(const Exemplar& e) {
  std::string what = "exemplar '" + e.name + "'";
  std::string full = impl_->ctx(what);
  if (std::string p = nameProblem(e.name); !p.empty()) throw Error(full + ": " + p);
  detail::checkTextSize(e.failure_reason, kMaxReasonBytes, full + ": failure_reason");
  detail::checkTextSize(e.suspect_reason, kMaxReasonBytes, full + ": suspect_reason");
  const char* role = toString(e.role);
  const char* state = toString(e.state == ExemplarState::Suspect ? ExemplarState::Extracted : e.state);
  if (e.state == ExemplarState::Suspect && e.suspect_reason.empty()) throw Error(full + ": a suspect exemplar needs a reason");
  AnnotationRow row = prepareAnnotation(e.annotation, full + ": annotation");  // encode outside the lock
  auto t = impl_->txn(what);
  std::string medium_label = impl_->mediumLabel(e.medium_id);
  medium(e.medium_id);
  if (findExemplar(e.medium_id, e.name))
    impl_->fail(what, "an exemplar of that name already exists in " + medium_label);
  checkCaptureOf(*this, *impl_, e.capture_id, e.medium_id, what, "capture");
  if (e.annotation.before_capture_id)
    checkCaptureOf(*this, *impl_, *e.annotation.before_capture_id, e.medium_id, what, "before capture");
  auto s = impl_->stmt(
      "INSERT INTO exemplars (medium_id, capture_id, role, name, state, failure_reason, created_at, suspect_reason, "
      "accepted) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", what);
  s.bind(1, e.medium_id).bind(2, e.capture_id).bind(3, role).bind(4, e.name).bind(5, state);
  s.bind(6, e.failure_reason).bind(7, e.created_at.empty() ? nowUtc() : e.created_at);
  s.bind(8, e.suspect_reason).bind(9, e.accepted && e.state != ExemplarState::Suspect ? 1 : 0);
  s.run();
  std::int64_t id = sqlite3_last_insert_rowid(impl_->conn.get());
  auto a = impl_->stmt(
      "INSERT INTO annotations (exemplar_id, region_x, region_y, region_w, region_h, spine, "
      "background_spine, mask, foreground_mask, background_mask, attenuation_mask, "
      "mask_threshold, before_capture_id, before_alignment, extra_json, footprint_density) "
      "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", what);
  a.bind(1, id);
  bindAnnotation(a, 2, e.annotation, row);
  a.run();
  t.commit();
  return id;
}

Exemplar Library::exemplar(std::int64_t id) const {
  std::string what = "exemplar " + std::to_string(id);
  auto s = impl_->stmt(std::string(kExemplarSelect) + "WHERE e.id = ?", what);
  s.bind(1, id);
  if (!s.step()) impl_->fail(what, "no such exemplar");
  return readExemplar(s, *impl_);
}

std::optional<Exemplar> Library::findExemplar(std::int64_t medium_id, const std::string& name) const {
  auto s = impl_->stmt(std::string(kExemplarSelect) + "WHERE e.medium_id = ? AND e.name = ?",
                       "exemplar '" + name + "'");
  s.bind(1, medium_id).bind(2, name);
  if (!s.step()) return std::nullopt;
  return readExemplar(s, *impl_);
}

namespace {
/// The medium's exemplars in id order; with `unreadable`, a row failing the read checks is
/// left out and its error kept there, otherwise it throws.
std::vector<Exemplar> listExemplars(const detail::LibraryState& impl, std::int64_t medium_id,
                                    std::optional<Role> role, std::vector<std::string>* unreadable) {
  std::string sql = std::string(kExemplarSelect) + "WHERE e.medium_id = ? ";
  if (role) sql += "AND e.role = ? ";
  sql += "ORDER BY e.id";
  auto s = impl.stmt(sql, impl.mediumLabel(medium_id) + ": exemplars");
  s.bind(1, medium_id);
  if (role) s.bind(2, toString(*role));
  std::vector<Exemplar> out;
  while (s.step()) {
    if (!unreadable) {
      out.push_back(readExemplar(s, impl));
      continue;
    }
    try {
      out.push_back(readExemplar(s, impl));
    } catch (const Error& e) {  // this row's content: the statement itself goes on
      unreadable->push_back(e.what());
    }
  }
  return out;
}
}  // namespace

std::vector<Exemplar> Library::exemplars(std::int64_t medium_id, std::optional<Role> role) const {
  return listExemplars(*impl_, medium_id, role, nullptr);
}

std::vector<Exemplar> Library::exemplars(std::int64_t medium_id, std::optional<Role> role,
                                         std::vector<std::string>& unreadable) const {
  return listExemplars(*impl_, medium_id, role, &unreadable);
}

std::vector<std::int64_t> Library::exemplarIdsOfCapture(std::int64_t capture_id) const {
  auto s = impl_->stmt("SELECT id FROM exemplars WHERE capture_id = ? OR id IN "
                       "(SELECT exemplar_id FROM annotations WHERE before_capture_id = ?) ORDER BY id",
                       "exemplars of capture " + std::to_string(capture_id));
  s.bind(1, capture_id).bind(2, capture_id);
  std::vector<std::int64_t> out;
  while (s.step()) out.push_back(s.int64(0));
  return out;
}

void Library::updateAnnotation(std::int64_t exemplar_id, const Annotation& a) {
  std::string what = impl_->exemplarLabel(exemplar_id);
  AnnotationRow row = prepareAnnotation(a, impl_->ctx(what + ": annotation"));
  auto t = impl_->txn(what);
  auto e = impl_->stmt("SELECT medium_id FROM exemplars WHERE id = ?", what);
  e.bind(1, exemplar_id);
  if (!e.step()) impl_->fail(what, "no such exemplar");
  if (a.before_capture_id)
    checkCaptureOf(*this, *impl_, *a.before_capture_id, e.int64(0), what, "before capture");
  auto s = impl_->stmt(
      "UPDATE annotations SET region_x = ?, region_y = ?, region_w = ?, region_h = ?, spine = ?, "
      "background_spine = ?, mask = ?, foreground_mask = ?, background_mask = ?, "
      "attenuation_mask = ?, mask_threshold = ?, before_capture_id = ?, before_alignment = ?, "
      "extra_json = ?, footprint_density = ? WHERE exemplar_id = ?", what);
  bindAnnotation(s, 1, a, row);
  s.bind(16, exemplar_id);
  s.run();
  if (sqlite3_changes(impl_->conn.get()) != 1) impl_->fail(what, "has no annotation row");
  // What was derived from the old marks no longer matches them: back to "annotated", to be
  // extracted again (the runtime paints only extracted exemplars).
  impl_->stmt("UPDATE exemplars SET state = 'annotated', failure_reason = '', suspect_reason = '', accepted = 0 WHERE id = ?", what)
      .bind(1, exemplar_id)
      .run();
  impl_->stmt("DELETE FROM derived WHERE exemplar_id = ?", what).bind(1, exemplar_id).run();
  t.commit();
}

void Library::deleteExemplar(std::int64_t exemplar_id) {
  std::string what = impl_->exemplarLabel(exemplar_id);
  auto t = impl_->txn(what);
  impl_->stmt("DELETE FROM exemplars WHERE id = ?", what).bind(1, exemplar_id).run();
  if (sqlite3_changes(impl_->conn.get()) != 1) impl_->fail(what, "no such exemplar");
  t.commit();
}

// --- derived -------------------------------------------------------------------------------

void Library::replaceDerived(std::int64_t exemplar_id, const std::vector<Derived>& items,
                             ExemplarState state, const std::string& failure_reason) {
  std::string what = impl_->exemplarLabel(exemplar_id);
  const char* state_text = toString(state);
  if (state == ExemplarState::Failed && failure_reason.empty())
    impl_->fail(what, "a failed exemplar needs a failure reason");
  if (state == ExemplarState::Suspect && failure_reason.empty())
    impl_->fail(what, "a suspect exemplar needs a reason");
  // Suspect is stored as extracted with its reason (migration 0004).
  if (state == ExemplarState::Suspect) state_text = toString(ExemplarState::Extracted);
  detail::checkTextSize(failure_reason, kMaxReasonBytes, impl_->ctx(what + ": reason"));
  // Encode before taking the write lock: PNG encoding is the slow part.
  std::vector<std::vector<std::uint8_t>> images;
  std::set<std::string> names;
  for (const Derived& d : items) {
    std::string dw = what + ": derived '" + d.name + "'";
    if (d.name.empty() || d.name.size() > 100) impl_->fail(dw, "name must be 1..100 bytes");
    if (!names.insert(d.name).second) impl_->fail(dw, "name given twice");
    if (d.image.empty() && d.json.empty()) impl_->fail(dw, "has neither image nor json");
    if (d.json.size() > kMaxDerivedJsonBytes)
      impl_->fail(dw, "json is " + std::to_string(d.json.size()) + " bytes, over the " +
                          std::to_string(kMaxDerivedJsonBytes) + " byte limit");
    if (!d.json.empty() && !nlohmann::json::accept(d.json)) impl_->fail(dw, "json is not valid JSON");
    try {
      images.push_back(d.image.empty() ? std::vector<std::uint8_t>{} : encodePng(d.image));
    } catch (const Error& e) {
      impl_->fail(dw, e.what());
    }
  }
  auto t = impl_->txn(what);
  auto st = impl_->stmt("UPDATE exemplars SET state = ?, failure_reason = ?, suspect_reason = ?, accepted = 0 WHERE id = ?", what);
  st.bind(1, state_text).bind(2, state == ExemplarState::Failed ? failure_reason : std::string());
  st.bind(3, state == ExemplarState::Suspect ? failure_reason : std::string());
  st.bind(4, exemplar_id).run();
  if (sqlite3_changes(impl_->conn.get()) != 1) impl_->fail(what, "no such exemplar");
  impl_->stmt("DELETE FROM derived WHERE exemplar_id = ?", what).bind(1, exemplar_id).run();
  auto ins = impl_->stmt("INSERT INTO derived (exemplar_id, name, image, json) VALUES (?, ?, ?, ?)", what);
  for (std::size_t i = 0; i < items.size(); ++i) {
    ins.setContext(impl_->ctx(what + ": derived '" + items[i].name + "'"));
    ins.bind(1, exemplar_id).bind(2, items[i].name).bindBlob(3, images[i]);
    if (items[i].json.empty()) ins.bindNull(4); else ins.bind(4, items[i].json);
    ins.run();
    ins.reset();
  }
  t.commit();
}

void Library::acceptExemplar(std::int64_t exemplar_id) {
  std::string what = impl_->exemplarLabel(exemplar_id);
  auto t = impl_->txn(what);
  auto s = impl_->stmt("SELECT state, suspect_reason, accepted FROM exemplars WHERE id = ?", what);
  s.bind(1, exemplar_id);
  if (!s.step()) impl_->fail(what, "no such exemplar");
  const bool suspect = s.text(0) == "extracted" && !s.text(1).empty() && s.int64(2) == 0;
  s.reset();
  if (!suspect) impl_->fail(what, "is not suspect (only a suspect exemplar is accepted)");
  impl_->stmt("UPDATE exemplars SET accepted = 1 WHERE id = ?", what).bind(1, exemplar_id).run();
  t.commit();
}

void Library::markFailed(std::int64_t exemplar_id, const std::string& reason) {
  replaceDerived(exemplar_id, {}, ExemplarState::Failed, reason.empty() ? "failed" : reason);
}

namespace {
Derived readDerived(const Statement& s, const detail::LibraryState& impl, const std::string& exemplar) {
  Derived d;
  d.name = s.text(0);
  std::string what = impl.ctx(exemplar + ": derived '" + d.name + "'");
  if (!s.isNull(1)) d.image = decodeImage(s.blob(1), impl.limits, what);
  if (!s.isNull(2)) {
    detail::checkColumnSize(s, 2, kMaxDerivedJsonBytes, what + ": json");
    d.json = s.text(2);
  }
  return d;
}
}  // namespace

std::vector<Derived> Library::derived(std::int64_t exemplar_id) const {
  std::string what = impl_->exemplarLabel(exemplar_id);
  auto s = impl_->stmt("SELECT name, image, json FROM derived WHERE exemplar_id = ? ORDER BY name", what);
  s.bind(1, exemplar_id);
  std::vector<Derived> out;
  while (s.step()) out.push_back(readDerived(s, *impl_, what));
  return out;
}

std::optional<Derived> Library::derived(std::int64_t exemplar_id, const std::string& name) const {
  std::string what = impl_->exemplarLabel(exemplar_id);
  auto s = impl_->stmt("SELECT name, image, json FROM derived WHERE exemplar_id = ? AND name = ?", what);
  s.bind(1, exemplar_id).bind(2, name);
  if (!s.step()) return std::nullopt;
  return readDerived(s, *impl_, what);
}

cv::Mat Library::derivedImage(std::int64_t exemplar_id, const std::string& name) const {
  std::string what = impl_->exemplarLabel(exemplar_id) + ": derived '" + name + "'";
  auto s = impl_->stmt("SELECT image FROM derived WHERE exemplar_id = ? AND name = ?", what);
  s.bind(1, exemplar_id).bind(2, name);
  if (!s.step()) impl_->fail(what, "no such derived record");
  if (s.isNull(0)) impl_->fail(what, "has no image");
  return decodeImage(s.blob(0), impl_->limits, impl_->ctx(what));
}

}  // namespace realbrush::db
