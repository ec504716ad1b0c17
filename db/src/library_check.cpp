// Library::check: SQLite's integrity_check, foreign keys, then every image blob's header is
// within limits and decodes. Problems come back as text lines naming the record.
#include "image_codec.hpp"
#include "library_impl.hpp"

namespace realbrush::db {

using detail::Statement;

std::vector<std::string> Library::check(const std::function<void(int, int)>& progress) const {
  std::vector<std::string> problems;
  const Impl& im = *impl_;
  {
    auto s = im.stmt("PRAGMA integrity_check(50)", "integrity_check");
    while (s.step())
      if (s.text(0) != "ok") problems.push_back(im.ctx("integrity_check: " + s.text(0)));
  }
  {
    auto s = im.stmt("PRAGMA foreign_key_check", "foreign_key_check");
    while (s.step())
      problems.push_back(im.ctx(s.text(0) + " row " + std::to_string(s.int64(1)) +
                                ": broken reference to " + s.text(2)));
  }
  // Every image blob, named as its record: label, blob, format (NULL for derived/masks).
  static const char* kBlobs[] = {
      "SELECT 'capture ' || id || ' ''' || original_name || '''', id, format FROM captures",
      "SELECT 'calibration ' || id || ' ''' || name || ''': flat_field', id, NULL FROM calibrations "
      "WHERE flat_field IS NOT NULL",
      "SELECT 'exemplar ' || e.id || ' ''' || e.name || ''': mask', e.id, NULL FROM annotations a "
      "JOIN exemplars e ON e.id = a.exemplar_id WHERE a.mask IS NOT NULL",
      "SELECT 'exemplar ' || e.id || ' ''' || e.name || ''': foreground_mask', e.id, NULL FROM annotations a "
      "JOIN exemplars e ON e.id = a.exemplar_id WHERE a.foreground_mask IS NOT NULL",
      "SELECT 'exemplar ' || e.id || ' ''' || e.name || ''': background_mask', e.id, NULL FROM annotations a "
      "JOIN exemplars e ON e.id = a.exemplar_id WHERE a.background_mask IS NOT NULL",
      "SELECT 'exemplar ' || e.id || ' ''' || e.name || ''': attenuation_mask', e.id, NULL FROM annotations a "
      "JOIN exemplars e ON e.id = a.exemplar_id WHERE a.attenuation_mask IS NOT NULL",
      "SELECT 'exemplar ' || e.id || ' ''' || e.name || ''': derived ''' || d.name || '''', d.rowid, NULL "
      "FROM derived d JOIN exemplars e ON e.id = d.exemplar_id WHERE d.image IS NOT NULL",
  };
  // The blob itself is fetched one at a time by rowid so a listing never holds many in memory.
  static const char* kFetch[] = {
      "SELECT bytes FROM captures WHERE id = ?",
      "SELECT flat_field FROM calibrations WHERE id = ?",
      "SELECT mask FROM annotations WHERE exemplar_id = ?",
      "SELECT foreground_mask FROM annotations WHERE exemplar_id = ?",
      "SELECT background_mask FROM annotations WHERE exemplar_id = ?",
      "SELECT attenuation_mask FROM annotations WHERE exemplar_id = ?",
      "SELECT image FROM derived WHERE rowid = ?",
  };
  struct Item { int kind; std::string label; std::int64_t key; std::string format; };
  std::vector<Item> items;
  for (int k = 0; k < 7; ++k) {
    auto s = im.stmt(kBlobs[k], "listing blobs");
    while (s.step()) items.push_back({k, s.text(0), s.int64(1), s.isNull(2) ? "" : s.text(2)});
  }
  const int total = static_cast<int>(items.size());
  for (int i = 0; i < total; ++i) {
    const Item& it = items[static_cast<std::size_t>(i)];
    if (progress) progress(i, total);
    try {
      if (it.format == "raw") continue;  // capture/ decodes RAW; rb-media check notes these
      auto f = im.stmt(kFetch[it.kind], it.label);
      f.bind(1, it.key);
      if (!f.step()) continue;  // deleted meanwhile
      auto bytes = f.blob(0);
      cv::Mat img = decodeImage(bytes, im.limits, im.ctx(it.label));
      if (!it.format.empty()) {
        auto h = peekImageHeader(bytes);
        if (h && h->format != it.format)
          problems.push_back(im.ctx(it.label + ": stored as " + it.format + " but the bytes are " + h->format));
      }
    } catch (const Error& e) {
      problems.push_back(e.what());
    }
  }
  if (progress) progress(total, total);
  return problems;
}

}  // namespace realbrush::db
