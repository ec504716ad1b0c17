// File import and the one path by which photos (from files or cameras) become captures.
#include <algorithm>
#include <cctype>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <ostream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include "realbrush/capture/import.hpp"

#include "realbrush/capture/split.hpp"

namespace realbrush::capture {

using json = nlohmann::json;

std::string sha256Hex(const std::vector<std::uint8_t>& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("sha256: OpenSSL digest failed");
  std::ostringstream s;
  for (unsigned i = 0; i < n; ++i) s << std::hex << std::setw(2) << std::setfill('0') << int(md[i]);
  return s.str();
}

std::vector<std::filesystem::path> expandImportPaths(const std::vector<std::filesystem::path>& paths) {
  static const char* exts[] = {"jpg", "jpeg", "png", "tif", "tiff", "dng", "cr2", "cr3", "crw", "nef", "nrw",
                               "arw", "srf", "sr2", "orf", "rw2", "raf", "pef", "srw", "raw", "rwl", "3fr", "erf"};
  std::vector<std::filesystem::path> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (!std::filesystem::is_directory(p, ec)) {
      out.push_back(p);  // a missing file is reported by importFile, naming it
      continue;
    }
    std::vector<std::filesystem::path> found;
    for (auto& e : std::filesystem::directory_iterator(p)) {
      if (!e.is_regular_file()) continue;
      std::string ext = e.path().extension().string();
      if (!ext.empty()) ext.erase(0, 1);
      std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
      if (std::find(std::begin(exts), std::end(exts), ext) != std::end(exts)) found.push_back(e.path());
    }
    std::sort(found.begin(), found.end());
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

namespace {

std::vector<std::uint8_t> readWhole(const std::filesystem::path& file, const DecodeLimits& lim) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw ImportError(file.string() + ": " + (std::filesystem::exists(file, ec) ? "not a regular file" : "no such file"));
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw ImportError(file.string() + ": cannot read its size (" + ec.message() + ")");
  if (static_cast<std::int64_t>(size) > lim.max_file_bytes)
    throw ImportError(file.string() + ": file is " + std::to_string(size >> 20) + " MiB, over the " +
                      std::to_string(lim.max_file_bytes >> 20) + " MiB limit");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ImportError(file.string() + ": cannot open");
  std::vector<std::uint8_t> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (static_cast<std::size_t>(in.gcount()) != size) throw ImportError(file.string() + ": short read");
  return bytes;
}

}  // namespace

ImportOutcome storePhoto(db::Library& lib, std::int64_t medium_id, const Photo& photo, const DecodeLimits& limits,
                         Polarity polarity) {
  ImportOptions o;
  o.limits = limits;
  o.polarity = polarity;
  return storePhoto(lib, medium_id, photo, o);
}

ImportOutcome storePhoto(db::Library& lib, std::int64_t medium_id, const Photo& photo, const ImportOptions& options) {
  const DecodeLimits& limits = options.limits;
  const Polarity polarity = options.polarity;
  const std::string name = photo.original_name.empty() ? std::string("photo") : photo.original_name;
  ImportOutcome out;
  out.file = name;
  // Decoding the whole photo (not just the header) proves it is complete before it is stored:
  // a photo cut short mid-transfer must not become a record.
  const PhotoHeader h = readPhotoHeader(photo.bytes, name, limits);
  const cv::Mat decoded = decodePhoto(photo.bytes, name, limits);
  const std::string sha = sha256Hex(photo.bytes);
  if (auto existing = lib.findCaptureBySha256(medium_id, sha)) {
    out.status = ImportOutcome::Status::Duplicate;
    out.capture_id = existing;
    out.message = name + ": already in the library as capture " + std::to_string(*existing) + " (same bytes); skipped";
    return out;
  }
  json meta = json::parse(h.metadata_json);
  if (!photo.metadata_json.empty() && photo.metadata_json != "{}") {
    try {
      meta["device"] = json::parse(photo.metadata_json);
    } catch (const json::exception&) {
      meta["device_raw"] = photo.metadata_json;
    }
  }
  // Light paint on a dark ground, or the usual: declared, else read from the photo's border.
  const Polarity pol = polarity == Polarity::Auto ? detectPolarity(decoded) : polarity;
  meta["polarity"] = toString(pol);
  meta["polarity_from"] = polarity == Polarity::Auto ? "detected" : "declared";
  // A cut-out: its alpha is the strokes' mask (split uses it).
  if (!decodeAlpha(photo.bytes).empty()) meta["alpha"] = "cut-out";
  db::Capture c;
  c.medium_id = medium_id;
  c.bytes = photo.bytes;
  c.sha256 = sha;
  c.format = h.format;
  c.width = h.width;
  c.height = h.height;
  c.source = photo.source.empty() ? "file" : photo.source;
  // The device knows who it is; EXIF fills in when it does not (plain files).
  const std::string exif_model = h.camera_make.empty() || h.camera_model.rfind(h.camera_make, 0) == 0
                                     ? h.camera_model
                                     : h.camera_make + " " + h.camera_model;
  c.camera_model = !photo.camera_model.empty() ? photo.camera_model : exif_model;
  c.camera_serial = !photo.camera_serial.empty() ? photo.camera_serial : h.camera_serial;
  c.port = photo.port;
  c.taken_at = !h.taken_at.empty() ? h.taken_at : photo.taken_at;
  c.original_name = photo.original_name;
  if (!options.exemplar_role.empty()) meta["exemplar_role"] = options.exemplar_role;
  c.metadata_json = meta.dump();
  const auto duplicate = [&](std::int64_t existing) {
    out.status = ImportOutcome::Status::Duplicate;
    out.capture_id = existing;
    out.message = name + ": already in the library as capture " + std::to_string(existing) + " (same bytes); skipped";
    return out;
  };
  try {
    lib.transaction([&] {
      // Looked up again under the write lock: another import may have stored it meanwhile.
      if (auto existing = lib.findCaptureBySha256(medium_id, sha)) {
        out.capture_id = existing;
        return;
      }
      out.capture_id = lib.addCapture(c);
      out.status = ImportOutcome::Status::Imported;
      if (options.with_capture) options.with_capture(*out.capture_id);
    });
  } catch (const db::Error&) {
    // Stored by another process between our look and our write: a duplicate, not a failure.
    if (auto existing = lib.findCaptureBySha256(medium_id, sha)) return duplicate(*existing);
    throw;
  }
  if (out.status != ImportOutcome::Status::Imported) return duplicate(*out.capture_id);
  out.status = ImportOutcome::Status::Imported;
  out.message = name + ": imported as capture " + std::to_string(*out.capture_id) + " (" + h.format + ", " +
                std::to_string(h.width) + "x" + std::to_string(h.height) +
                (pol == Polarity::LightOnDark ? ", light on dark" : "") + (meta.contains("alpha") ? ", cut-out: alpha is the mask" : "") +
                ")";
  return out;
}

ImportOutcome importFile(db::Library& lib, std::int64_t medium_id, const std::filesystem::path& file,
                         const ImportOptions& options) {
  ImportOutcome out;
  out.file = file;
  try {
    Photo p;
    p.bytes = readWhole(file, options.limits);
    p.original_name = file.filename().string();
    p.source = "file";
    std::error_code ec;
    p.port = std::filesystem::absolute(file, ec).string();
    // storePhoto names the photo by its file name; errors should name the path given.
    try {
      out = storePhoto(lib, medium_id, p, options);
    } catch (const ImportError& e) {
      std::string msg = e.what();
      const std::string prefix = p.original_name + ": ";
      if (msg.rfind(prefix, 0) == 0) msg = file.string() + ": " + msg.substr(prefix.size());
      throw ImportError(msg);
    }
    out.file = file;
    if (out.status != ImportOutcome::Status::Failed) {
      const std::string prefix = p.original_name + ": ";
      if (out.message.rfind(prefix, 0) == 0) out.message = file.string() + ": " + out.message.substr(prefix.size());
    }
  } catch (const ImportError& e) {
    out.status = ImportOutcome::Status::Failed;
    out.message = e.what();
  } catch (const db::Error& e) {
    out.status = ImportOutcome::Status::Failed;
    out.message = file.string() + ": library refused it: " + e.what();
  }
  return out;
}

std::vector<ImportOutcome> importFiles(db::Library& lib, std::int64_t medium_id,
                                       const std::vector<std::filesystem::path>& paths, const ImportOptions& options) {
  const auto files = expandImportPaths(paths);
  std::vector<ImportOutcome> out;
  out.reserve(files.size());
  for (std::size_t i = 0; i < files.size(); ++i) {
    out.push_back(importFile(lib, medium_id, files[i], options));
    if (options.progress) options.progress(static_cast<int>(i + 1), static_cast<int>(files.size()), files[i]);
  }
  return out;
}

void drawProgressBar(std::ostream& out, int done, int total, const std::string& label) {
  constexpr int kWidth = 30;
  const int filled = total > 0 ? done * kWidth / total : kWidth;
  out << "\r[" << std::string(static_cast<std::size_t>(filled), '#')
      << std::string(static_cast<std::size_t>(kWidth - filled), '.') << "] " << std::setw(4) << done << "/" << total
      << "  " << label.substr(0, 40) << "\x1b[K";
  if (done == total) out << "\n";
  out.flush();
}

}  // namespace realbrush::capture
