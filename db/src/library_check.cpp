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
  // CHECK constraints, run explicitly: a read-only open's quick_check and integrity_check do
  // not verify them on every SQLite build, and a hostile file can hold rows that break them.
  // One query per constraint of the migrations' tables (db/migrations), each naming the rows.
  {
    static const char* const kConstraints[][2] = {
        {"media", "NOT (length(name) BETWEEN 1 AND 200)"},
        {"calibrations", "rectified_w < 0 OR rectified_h < 0"},
        {"captures", "length(sha256) <> 64"},
        {"captures", "format NOT IN ('jpeg', 'png', 'tiff', 'raw')"},
        {"captures", "width < 0 OR height < 0"},
        {"exemplars", "role NOT IN ('shape', 'smear', 'smudge')"},
        {"exemplars", "NOT (length(name) BETWEEN 1 AND 200)"},
        {"exemplars", "state NOT IN ('annotated', 'extracted', 'failed')"},
        {"exemplars", "accepted NOT IN (0, 1)"},
        {"annotations", "region_w < 0 OR region_h < 0"},
        {"derived", "NOT (length(name) BETWEEN 1 AND 100)"},
    };
    for (const auto& [table, cond] : kConstraints) {
      auto s = im.stmt(std::string("SELECT rowid FROM ") + table + " WHERE " + cond + " LIMIT 20",
                       std::string("checking ") + table);
      while (s.step())
        problems.push_back(im.ctx(std::string(table) + " row " + std::to_string(s.int64(0)) +
                                  ": breaks the CHECK constraint (" + cond + " is true)"));
    }
  }
  // Names are single path components (nameProblem); files written before that rule may
  // hold names a tool would turn into a path outside its folder.
  {
    auto m = im.stmt("SELECT id, name FROM media ORDER BY id", "listing media");
    while (m.step())
      if (std::string p = nameProblem(m.text(1)); !p.empty())
        problems.push_back(im.ctx("medium " + std::to_string(m.int64(0)) + " '" + printable(m.text(1)) + "': " + p +
                                  " (rename it: rb-media rename)"));
    auto e = im.stmt("SELECT id, name FROM exemplars ORDER BY id", "listing exemplar names");
    while (e.step())
      if (std::string p = nameProblem(e.text(1)); !p.empty())
        problems.push_back(im.ctx("exemplar " + std::to_string(e.int64(0)) + " '" + printable(e.text(1)) + "': " + p));
  }
  // A capture imported with --role whose exemplar is missing (a kill between the two before
  // they shared one transaction): the capture's metadata records the role it asked for.
  {
    auto c = im.stmt("SELECT c.id, c.original_name, json_extract(c.metadata_json, '$.exemplar_role') FROM captures c "
                     "WHERE json_valid(c.metadata_json) AND json_extract(c.metadata_json, '$.exemplar_role') IS NOT NULL "
                     "AND NOT EXISTS (SELECT 1 FROM exemplars e WHERE e.capture_id = c.id) ORDER BY c.id",
                     "captures without their exemplar");
    while (c.step())
      problems.push_back(im.ctx("capture " + std::to_string(c.int64(0)) + " '" + printable(c.text(1)) +
                                "': imported with --role " + printable(c.text(2)) +
                                " but has no exemplar (rerun the same rb-capture import to add it)"));
  }
  try {
    media();  // descriptions within limits
  } catch (const Error& e) {
    problems.push_back(e.what());
  }
  enum Kind { kCapture, kCalibration, kExemplar, kDerived };
  struct Item { Kind kind; std::int64_t key; std::string label; std::string format; };
  std::vector<Item> items;
  {
    auto s = im.stmt("SELECT id, original_name, format FROM captures ORDER BY id", "listing captures");
    while (s.step())
      items.push_back({kCapture, s.int64(0), "capture " + std::to_string(s.int64(0)) + " '" + printable(s.text(1)) + "'", s.text(2)});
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
          auto f = im.stmt("SELECT bytes, sha256, length(bytes) FROM captures WHERE id = ?", it.label);
          f.bind(1, it.key);
          if (!f.step()) break;  // deleted meanwhile
          if (f.int64(2) > im.limits.max_blob_bytes) {
            problems.push_back(im.ctx(it.label + ": " + std::to_string(f.int64(2)) + " bytes, over the " +
                                      std::to_string(im.limits.max_blob_bytes) + " byte limit"));
            break;
          }
          auto bytes = f.blob(0);
          // The original bytes must be what was stored: a flipped byte is found here even where
          // the image still decodes.
          if (detail::sha256Hex(bytes) != f.text(1)) {
            problems.push_back(im.ctx(it.label + ": bytes do not match the stored SHA-256 (the photo was altered or damaged)"));
            break;
          }
          if (it.format == "raw") break;  // capture/ decodes RAW; rb-media check notes these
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
          if (!f.isNull(1)) detail::checkColumnSize(f, 1, kMaxDerivedJsonBytes, im.ctx(it.label + ": json"));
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
