// Library::check: SQLite's integrity_check and foreign keys, then every record that holds an
// image or structured text is read the way the program reads it: capture bytes and derived
// images within limits and decoding, calibrations and exemplars (masks, spines, matrices)
// parsing, derived JSON valid. Problems come back as text lines naming the record.
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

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
  enum Kind { kCapture, kCalibration, kExemplar, kDerived };
  struct Item { Kind kind; std::int64_t key; std::string label; std::string format; };
  std::vector<Item> items;
  {
    auto s = im.stmt("SELECT id, original_name, format FROM captures ORDER BY id", "listing captures");
    while (s.step())
      items.push_back({kCapture, s.int64(0), "capture " + std::to_string(s.int64(0)) + " '" + s.text(1) + "'", s.text(2)});
    auto c = im.stmt("SELECT id FROM calibrations ORDER BY id", "listing calibrations");
    while (c.step()) items.push_back({kCalibration, c.int64(0), "", ""});
    auto e = im.stmt("SELECT id FROM exemplars ORDER BY id", "listing exemplars");
    while (e.step()) items.push_back({kExemplar, e.int64(0), "", ""});
    auto d = im.stmt("SELECT d.rowid, 'exemplar ' || e.id || ' ''' || e.name || ''': derived ''' || d.name || '''' "
                     "FROM derived d JOIN exemplars e ON e.id = d.exemplar_id ORDER BY d.rowid", "listing derived");
    while (d.step()) items.push_back({kDerived, d.int64(0), d.text(1), ""});
  }
  const int total = static_cast<int>(items.size());
  for (int i = 0; i < total; ++i) {
    const Item& it = items[static_cast<std::size_t>(i)];
    if (progress) progress(i, total);
    try {
      switch (it.kind) {
        case kCapture: {
          if (it.format == "raw") break;  // capture/ decodes RAW; rb-media check notes these
          auto f = im.stmt("SELECT bytes FROM captures WHERE id = ?", it.label);
          f.bind(1, it.key);
          if (!f.step()) break;  // deleted meanwhile
          auto bytes = f.blob(0);
          decodeImage(bytes, im.limits, im.ctx(it.label), cv::IMREAD_UNCHANGED);
          auto h = peekImageHeader(bytes);
          if (h && h->format != it.format)
            problems.push_back(im.ctx(it.label + ": stored as " + it.format + " but the bytes are " + h->format));
          break;
        }
        case kCalibration: calibration(it.key); break;
        case kExemplar: exemplar(it.key); break;
        case kDerived: {
          auto f = im.stmt("SELECT image, json FROM derived WHERE rowid = ?", it.label);
          f.bind(1, it.key);
          if (!f.step()) break;
          if (!f.isNull(0)) decodeImage(f.blob(0), im.limits, im.ctx(it.label));
          if (!f.isNull(1) && !nlohmann::json::accept(f.text(1)))
            problems.push_back(im.ctx(it.label + ": json is not valid JSON"));
          break;
        }
      }
    } catch (const Error& e) {
      problems.push_back(e.what());
    }
  }
  if (progress) progress(total, total);
  return problems;
}

}  // namespace realbrush::db
