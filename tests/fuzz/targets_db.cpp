// Fuzz targets for what db/ reads from a library file someone else made: the whole file
// through Library's reads, the JSON text columns, and image blobs (headers, decode work).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fuzz_target.hpp"
#include "json_fields.hpp"
#include "realbrush/db/library.hpp"

namespace db = realbrush::db;
namespace fs = std::filesystem;

namespace {
/// Limits small enough that one input cannot make an execution slow (the defaults allow 512 MiB).
db::BlobLimits fuzzLimits() {
  db::BlobLimits l;
  l.max_blob_bytes = 16 << 20;
  l.max_image_side = 4096;
  l.max_image_pixels = 4'000'000;
  l.max_decoded_bytes = 16 << 20;
  l.max_tile_bytes = 4 << 20;
  return l;
}

const fs::path& scratch() {
  static const fs::path dir = [] {
    fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path d = base / ("rb-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}
}  // namespace

// A whole library file: opened read-only as rb-paint opens one, then every read the tools
// make (media, stats, sizes, exemplars with their annotations, derived records and digests,
// captures decoded, calibrations) and the full check.
RB_FUZZ_TARGET(library_file) {
  const fs::path file = scratch() / "input.rblib";
  for (const char* s : {"-wal", "-shm"}) fs::remove(file.string() + s);
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly, fuzzLimits());
    for (const db::Medium& m : lib.media()) {
      (void)lib.stats(m.id);
      (void)lib.sizes(m.id);
      std::vector<std::string> unreadable;
      for (const db::Exemplar& e : lib.exemplars(m.id, std::nullopt, unreadable)) {
        try {
          (void)lib.derived(e.id);
          (void)lib.derivedDigest(e.id, {});
        } catch (const db::Error&) {
        }
      }
      for (const db::Capture& c : lib.captures(m.id)) {
        try {
          (void)lib.capture(c.id, true);
          (void)lib.decodeCapture(c.id);
        } catch (const db::Error&) {
        }
      }
    }
    (void)lib.calibrations();
    (void)lib.check();
  } catch (const db::Error&) {
  }
  return 0;
}

// The JSON text columns db parses (spines, homographies, free-form objects): first byte picks.
RB_FUZZ_TARGET(record_json) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    switch (data[0] % 3) {
      case 0: (void)db::detail::polylineFromJson(text, "fuzz"); break;
      case 1: (void)db::detail::matrix9FromJson(text, "fuzz"); break;
      default: db::detail::checkJsonObject(text, "fuzz"); break;
    }
  } catch (const db::Error&) {
  }
  return 0;
}

// An image blob or photo: header peek, decode work (db::checkDecodeWork, libjpeg's warnings),
// then the decode itself, within limits.
RB_FUZZ_TARGET(image_header) {
  const std::vector<std::uint8_t> bytes(data, data + size);
  (void)db::peekImageHeader(bytes);
  try {
    db::checkDecodeWork(bytes, fuzzLimits(), "fuzz");
    (void)db::decodeImage(bytes, fuzzLimits(), "fuzz");
  } catch (const db::Error&) {
  }
  return 0;
}
