// rb-samples load: the sample photos and their rough annotations into a media library.
#include <fstream>
#include <iterator>
#include <map>

#include <nlohmann/json.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/samples/maker.hpp"

namespace realbrush::samples {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot open sample photo");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string describe(const std::string& medium, std::uint64_t seed) {
  const std::string what = medium == "oil"          ? "oil-like paint: bristle streaks, impasto blobs, opaque"
                           : medium == "watercolor" ? "watercolor-like: transparent, darkened edges, granulation"
                           : medium == "charcoal"   ? "dry charcoal: paper-grain breakup, dry gaps, ragged edges"
                                                    : "sample medium";
  return "Sample " + what + " (rb-samples, seed " + std::to_string(seed) + ")";
}

}  // namespace

LoadReport loadSamples(const LoadOptions& opts) {
  const SampleManifest m = readManifest(opts.samples);
  const bool existed = fs::exists(opts.library);
  LoadReport report;
  try {
    db::Library lib = existed ? db::Library::open(opts.library) : db::Library::create(opts.library);
    for (const auto& name : m.media)
      if (lib.findMedium(name) && !opts.replace)
        throw Error(opts.library.string() + ": already has a medium named '" + name +
                    "' (pass --replace to load the samples over it)");

    // Read and check every photo before touching the library.
    std::map<std::string, std::vector<std::uint8_t>> bytes;
    for (const auto& p : m.photos) {
      auto b = readBytes(m.dir / p.file);
      const auto header = db::peekImageHeader(b);
      if (!header || header->width != p.width || header->height != p.height)
        throw Error((m.dir / p.file).string() + ": not the " + std::to_string(p.width) + "x" +
                    std::to_string(p.height) + " JPEG the manifest describes");
      bytes.emplace(p.file, std::move(b));
    }

    lib.transaction([&] {
      for (const auto& medium : m.media) {
        if (auto old = lib.findMedium(medium)) lib.deleteMedium(old->id);
        db::Medium rec;
        rec.name = medium;
        rec.description = describe(medium, m.seed);
        const std::int64_t medium_id = lib.addMedium(rec);
        ++report.media;
        std::map<std::string, std::int64_t> capture_ids;
        for (const auto& p : m.photos) {
          if (p.medium != medium) continue;
          db::Capture c;
          c.medium_id = medium_id;
          c.bytes = bytes.at(p.file);
          c.format = "jpeg";
          c.width = p.width;
          c.height = p.height;
          c.source = "samples";
          c.camera_model = "rb-samples virtual camera";
          c.original_name = p.file;
          c.metadata_json = nlohmann::json{{"samples_seed", m.seed}, {"kind", p.kind}}.dump();
          capture_ids[p.file] = lib.addCapture(c);
          ++report.captures;
        }
        for (const auto& e : m.exemplars) {
          if (e.medium != medium) continue;
          const auto cap = capture_ids.find(e.photo_file);
          if (cap == capture_ids.end())
            throw Error("exemplar '" + e.name + "': photo '" + e.photo_file + "' is not in the manifest");
          db::Exemplar x;
          x.medium_id = medium_id;
          x.capture_id = cap->second;
          x.role = db::roleFromString(e.role);
          x.name = e.name;
          x.state = db::ExemplarState::Annotated;
          // What a user marks: region and rough spines. Masks stay empty: extraction suggests them.
          x.annotation.region = e.region;
          x.annotation.spine = e.rough_spine;
          x.annotation.background_spine = e.rough_background_spine;
          if (!e.before_photo_file.empty()) {
            const auto before = capture_ids.find(e.before_photo_file);
            if (before != capture_ids.end()) x.annotation.before_capture_id = before->second;
          }
          lib.addExemplar(x);
          if (x.role == db::Role::Shape) ++report.shapes;
          else if (x.role == db::Role::Smear) ++report.smears;
          else ++report.smudges;
        }
      }
    });
  } catch (...) {
    // A library this call created holds nothing worth keeping.
    if (!existed) {
      std::error_code ec;
      for (const char* suffix : {"", "-wal", "-shm", "-journal"})
        fs::remove(opts.library.string() + suffix, ec);
    }
    throw;
  }
  return report;
}

}  // namespace realbrush::samples
