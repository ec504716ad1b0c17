// rb-capture: photographs into a media library (tethered camera, webcam, files), capture
// sheets, calibration and splitting sheets of strokes. Thin layer over realbrush::capture.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>
#include <set>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "realbrush/capture/calibration.hpp"
#include "realbrush/capture/camera.hpp"
#include "realbrush/capture/import.hpp"
#include "realbrush/capture/sheet.hpp"
#include "realbrush/capture/split.hpp"

namespace rc = realbrush::capture;
namespace db = realbrush::db;
namespace fs = std::filesystem;

namespace {

db::Library openOrCreate(const fs::path& file) {
  if (fs::exists(file)) return db::Library::open(file);
  std::cerr << "[capture] creating library " << file << "\n";
  try {
    return db::Library::create(file);
  } catch (const db::Error&) {
    // Another process created it a moment ago (two imports starting at once): use theirs.
    if (fs::exists(file)) return db::Library::open(file);
    throw;
  }
}

std::int64_t mediumId(db::Library& lib, const std::string& name) {
  if (auto m = lib.findMedium(name)) return m->id;
  db::Medium m;
  m.name = name;
  std::cerr << "[capture] new medium '" << name << "'\n";
  try {
    return lib.addMedium(m);
  } catch (const db::Error&) {
    if (auto again = lib.findMedium(name)) return again->id;  // added by a concurrent import
    throw;
  }
}

cv::Mat readPhoto(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw rc::ImportError(file.string() + ": cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return rc::decodePhoto(bytes, file.string());
}

void writeImage(const fs::path& out, const cv::Mat& img) {
  if (out.extension().empty())
    throw std::runtime_error(out.string() + ": give the file an extension (.png, .jpg or .tif) so the format is known");
  const fs::path tmp = out.string() + ".tmp" + out.extension().string();
  bool ok = false;
  try {
    ok = cv::imwrite(tmp.string(), img);
  } catch (const cv::Exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error(out.string() + ": cannot write the image (" + e.err + ")");
  }
  if (!ok) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error(out.string() + ": cannot write the image (disk full, or no such folder?)");
  }
  fs::rename(tmp, out);
}

// A whole-frame exemplar for the capture, so the annotator finds it under its role.
void addWholeFrameExemplar(db::Library& lib, std::int64_t medium, std::int64_t capture, db::Role role,
                           const std::string& stem) {
  const db::Capture c = lib.capture(capture, false);
  db::Exemplar e;
  e.medium_id = medium;
  e.capture_id = capture;
  e.role = role;
  e.name = stem;
  for (int n = 2; lib.findExemplar(medium, e.name); ++n) e.name = stem + "-" + std::to_string(n);
  e.annotation.region = cv::Rect(0, 0, c.width, c.height);
  lib.addExemplar(e);
}

std::string stemOf(const std::string& name, std::int64_t capture) {
  const std::string s = fs::path(name).stem().string();
  // A camera's file name may be anything: exemplar names are single path components.
  return s.empty() || !db::nameProblem(s).empty() ? "capture-" + std::to_string(capture) : s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rb-capture: bring photographs of real strokes into a RealBrush library"};
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // --help shows each default

  // detect
  auto* detect = app.add_subcommand("detect", "List connected cameras (libgphoto2) and webcams (/dev/video*)");

  // capture
  std::string cam_spec, lib_file, medium, role = "shape";
  int count = 1;
  double interval = 2.0;
  bool no_exemplar = false;
  std::vector<std::string> sets;
  std::int64_t calibration_id = 0;
  auto* cap = app.add_subcommand("capture", "Take photos with a camera and store each whole, with how it was taken");
  cap->add_option("--camera", cam_spec,
                  "MODEL[@PORT] (libgphoto2), v4l2:/dev/videoN, or fake:FOLDER; see `rb-capture detect`")->required();
  cap->add_option("--library", lib_file, "library file (created if missing)")->required();
  cap->add_option("--medium", medium, "medium name (created if missing)")->required();
  cap->add_option("--role", role, "what the photos show: shape, smear or smudge")
      ->check(CLI::IsMember({"shape", "smear", "smudge"}));
  cap->add_option("--count", count, "number of photos in the series (1..10000)")->check(CLI::Range(1, 10000));
  cap->add_option("--interval", interval, "seconds between photos")->check(CLI::NonNegativeNumber);
  cap->add_option("--set", sets, "camera property before shooting, NAME=VALUE (e.g. iso=200)");
  cap->add_option("--calibration", calibration_id, "calibration id to reference from each capture");
  cap->add_flag("--no-exemplar", no_exemplar, "store captures only (split them later with `rb-capture split`)");

  // import
  std::vector<std::string> files;
  bool quiet = false;
  auto* imp = app.add_subcommand("import", "Import photo files and folders (JPEG, PNG, TIFF 8/16-bit, camera RAW)");
  imp->add_option("files", files, "files or folders (folders: their image files in name order)")->required();
  imp->add_option("--library", lib_file, "library file (created if missing)")->required();
  imp->add_option("--medium", medium, "medium name (created if missing)")->required();
  imp->add_option("--role", role, "also add a whole-frame exemplar with this role (shape, smear, smudge)")
      ->check(CLI::IsMember({"shape", "smear", "smudge"}));
  imp->add_option("--calibration", calibration_id, "calibration id to reference from each new capture");
  imp->add_flag("-q,--quiet", quiet, "no progress bar");
  std::string import_polarity = "auto";
  imp->add_option("--polarity", import_polarity,
                  "auto (detected from the photo's border), dark-on-light, or light-on-dark (light paint on a dark ground); "
                  "recorded with each capture for split. A PNG/TIFF alpha channel (a cut-out) is used as the mask")
      ->check(CLI::IsMember({"auto", "dark-on-light", "light-on-dark"}));

  // liveview
  std::string out_file;
  auto* live = app.add_subcommand("liveview", "Grab one live-view (preview) frame to a PNG");
  live->add_option("--camera", cam_spec, "camera spec, as for capture")->required();
  live->add_option("-o,--output", out_file, "output image (.png)")->required();

  // properties
  auto* props = app.add_subcommand("properties", "List a camera's properties, or set some with --set");
  props->add_option("--camera", cam_spec, "camera spec, as for capture")->required();
  props->add_option("--set", sets, "NAME=VALUE");

  // calibrate
  std::string white, flat, markers, name = "calibration", roi_text, rect_out;
  double ppm = 8.0;
  std::vector<std::int64_t> apply_to;
  bool apply_medium = false;
  auto* cal = app.add_subcommand("calibrate",
                                 "Compute a calibration (white reference, flat field, sheet rectification) and store it once");
  cal->add_option("--library", lib_file, "library file")->required();
  cal->add_option("--name", name, "calibration name (e.g. the session: 'studio-2026-12-13')");
  cal->add_option("--white", white, "photo of the paper or a grey card (default: the flat-field photo)");
  cal->add_option("--white-roi", roi_text, "where the card is in the white photo: X,Y,W,H (default: centre half)");
  cal->add_option("--flat", flat, "photo of the blank sheet, same light and camera position");
  cal->add_option("--markers", markers, "photo of the printed capture sheet (markers), same camera position");
  cal->add_option("--px-per-mm", ppm, "scale of the rectified sheet")->check(CLI::Range(1.0, 40.0));
  cal->add_option("--apply-to", apply_to, "capture ids that reference this calibration");
  cal->add_option("--medium", medium, "with --apply-medium: the medium");
  cal->add_flag("--apply-medium", apply_medium, "reference it from every capture of --medium without a calibration");
  cal->add_option("--rectified-out", rect_out, "write the markers photo, calibrated and rectified, here (to check)");

  // calibrated
  std::int64_t capture_id = 0;
  auto* calibrated = app.add_subcommand("calibrated", "Write a capture's calibrated image (derived; the original is unchanged)");
  calibrated->add_option("--library", lib_file, "library file")->required();
  calibrated->add_option("--capture", capture_id, "capture id")->required();
  calibrated->add_option("-o,--output", out_file, "output image (.png; 16-bit when the capture is)")->required();

  // markers
  rc::SheetLayout layout;
  auto* mk = app.add_subcommand("markers", "Write a printable capture sheet: four ArUco markers and a numbered grid");
  mk->add_option("-o,--output", out_file, "sheet.png or sheet.pdf (A4, 300 dpi; print at 100%)")->required();
  mk->add_option("--cols", layout.grid_cols, "grid columns")->check(CLI::Range(1, 10));
  mk->add_option("--rows", layout.grid_rows, "grid rows")->check(CLI::Range(1, 14));

  // split
  std::string mode = "components", prefix;
  auto* sp = app.add_subcommand("split", "Split a capture of many strokes into one exemplar per stroke");
  sp->add_option("--library", lib_file, "library file")->required();
  sp->add_option("--capture", capture_id, "capture id")->required();
  sp->add_option("--role", role, "role of the exemplars: shape, smear or smudge")
      ->check(CLI::IsMember({"shape", "smear", "smudge"}));
  sp->add_option("--mode", mode, "components (connected ink blobs) or grid (printed cells; needs a markers calibration)")
      ->check(CLI::IsMember({"components", "grid"}));
  sp->add_option("--prefix", prefix, "exemplar name prefix (default: the capture's file name)");
  sp->add_option("--cols", layout.grid_cols, "grid columns of the printed sheet");
  sp->add_option("--rows", layout.grid_rows, "grid rows of the printed sheet");
  std::string overview, polarity = "auto";
  bool no_grid = false;
  sp->add_option("--overview", overview, "write a picture of what was taken (mask outlines, names) and left out (reasons)");
  sp->add_option("--polarity", polarity, "auto (as recorded at import), dark-on-light or light-on-dark")
      ->check(CLI::IsMember({"auto", "dark-on-light", "light-on-dark"}));
  sp->add_flag("--no-grid", no_grid, "components mode: do not look for printed grid lines");

  CLI11_PARSE(app, argc, argv);

  try {
    if (*detect) {
      const auto cams = rc::detectCameras();
      if (cams.empty()) std::cerr << "no cameras found (USB cameras must be on and in PC/PTP mode)\n";
      for (const auto& c : cams) std::cout << c.backend << "\t" << c.model << "\t" << c.port << "\t--camera '" << c.spec() << "'\n";
      return 0;
    }
    if (*cap || *live || *props) {
      rc::Camera camera(rc::makeCameraFromSpec(cam_spec));
      camera.open().get();
      for (const auto& s : sets) {
        const auto eq = s.find('=');
        if (eq == std::string::npos) throw std::runtime_error("--set " + s + ": expected NAME=VALUE");
        camera.setProperty(s.substr(0, eq), s.substr(eq + 1)).get();
      }
      if (*props) {
        for (const auto& p : camera.properties().get()) {
          std::cout << p.name << "\t" << p.value << (p.read_only ? "\t(read-only)" : "") << "\t" << p.label;
          if (!p.choices.empty()) {
            std::cout << "\t[";
            for (std::size_t i = 0; i < p.choices.size(); ++i) std::cout << (i ? "|" : "") << p.choices[i];
            std::cout << "]";
          }
          std::cout << "\n";
        }
        return 0;
      }
      if (*live) {
        writeImage(out_file, camera.liveViewFrame().get());
        std::cerr << "live-view frame written to " << out_file << "\n";
        return 0;
      }
      db::Library lib = openOrCreate(lib_file);
      const std::int64_t mid = mediumId(lib, medium);
      const db::Role r = db::roleFromString(role);
      int photo_failures = 0;
      for (int i = 0; i < count; ++i) {
        if (i > 0) std::this_thread::sleep_for(std::chrono::duration<double>(interval));
        rc::Photo photo;
        for (int attempt = 1;; ++attempt) {
          try {
            photo = camera.captureOne().get();
            break;
          } catch (const rc::CameraError& e) {
            if (e.kind() != rc::CameraErrorKind::Busy || attempt == 3) throw;
            std::cerr << "[capture] " << e.what() << " (retry " << attempt << ")\n";
            std::this_thread::sleep_for(std::chrono::seconds(1));
          }
        }
        // One transaction per photo: the capture and its exemplar land together or not at all.
        // A bad photo (cut short, undecodable) is reported and the series goes on.
        rc::ImportOutcome o;
        try {
          lib.transaction([&] {
            o = rc::storePhoto(lib, mid, photo);
            if (o.status != rc::ImportOutcome::Status::Imported) return;
            if (calibration_id) lib.setCaptureCalibration(*o.capture_id, calibration_id);
            if (!no_exemplar) addWholeFrameExemplar(lib, mid, *o.capture_id, r, stemOf(photo.original_name, *o.capture_id));
          });
        } catch (const rc::ImportError& e) {
          ++photo_failures;
          std::cerr << "[" << (i + 1) << "/" << count << "] not stored: " << e.what()
                    << " (the camera's file is unchanged; the series goes on)\n";
          continue;
        }
        std::cout << "[" << (i + 1) << "/" << count << "] " << o.message << "\n";
      }
      if (photo_failures) {
        std::cerr << "rb-capture: " << photo_failures << " of " << count << " photos could not be stored\n";
        return 1;
      }
      return 0;
    }
    if (*imp) {
      db::Library lib = openOrCreate(lib_file);
      const std::int64_t mid = mediumId(lib, medium);
      std::vector<fs::path> paths(files.begin(), files.end());
      rc::ImportOptions opt;
      opt.polarity = rc::polarityFromString(import_polarity);
      if (!quiet)
        opt.progress = [](int done, int total, const fs::path& f) { rc::drawProgressBar(std::cerr, done, total, f.filename().string()); };
      const bool with_role = imp->count("--role") > 0;
      // Each photo is committed with its calibration reference and its whole-frame exemplar in
      // one transaction: a kill between them cannot leave a capture without its exemplar.
      fs::path current;
      if (with_role) opt.exemplar_role = role;
      opt.with_capture = [&](std::int64_t capture) {
        if (calibration_id) lib.setCaptureCalibration(capture, calibration_id);
        if (with_role) addWholeFrameExemplar(lib, mid, capture, db::roleFromString(role), stemOf(current.string(), capture));
      };
      int imported = 0, dup = 0, failed = 0, repaired = 0;
      const auto files = rc::expandImportPaths(paths);
      for (std::size_t i = 0; i < files.size(); ++i) {
        current = files[i];
        rc::ImportOutcome o = rc::importFile(lib, mid, files[i], opt);
        if (o.status == rc::ImportOutcome::Status::Imported) {
          ++imported;
        } else if (o.status == rc::ImportOutcome::Status::Duplicate) {
          ++dup;
          // A capture an older, killed import stored without the exemplar --role asked for.
          // Looked up and added in one transaction: a concurrent import may be adding it too.
          if (with_role && o.capture_id) {
            bool added = false;
            lib.transaction([&] {
              if (!lib.exemplarIdsOfCapture(*o.capture_id).empty()) return;
              addWholeFrameExemplar(lib, mid, *o.capture_id, db::roleFromString(role), stemOf(files[i].string(), *o.capture_id));
              added = true;
            });
            if (added) {
              o.message += "; added its missing " + role + " exemplar";
              ++repaired;
            }
          }
        } else {
          ++failed;
        }
        if (opt.progress) opt.progress(static_cast<int>(i + 1), static_cast<int>(files.size()), files[i]);
        (o.status == rc::ImportOutcome::Status::Failed ? std::cerr : std::cout) << o.message << "\n";
      }
      std::cout << imported << " imported, " << dup << " duplicates skipped, " << failed << " failed";
      if (repaired) std::cout << ", " << repaired << " missing exemplars added";
      std::cout << "\n";
      return failed ? 1 : 0;
    }
    if (*cal) {
      rc::CalibrationInputs in;
      in.name = name;
      in.params.px_per_mm = ppm;
      if (!white.empty()) in.white = readPhoto(white);
      if (!flat.empty()) in.flat = readPhoto(flat);
      if (!markers.empty()) in.markers = readPhoto(markers);
      if (in.white.empty() && in.flat.empty() && in.markers.empty())
        throw std::runtime_error("calibrate: give at least one of --white, --flat, --markers");
      if (!roi_text.empty()) {
        int x, y, w, h;
        if (std::sscanf(roi_text.c_str(), "%d,%d,%d,%d", &x, &y, &w, &h) != 4)
          throw std::runtime_error("--white-roi " + roi_text + ": expected X,Y,W,H");
        in.white_roi = cv::Rect(x, y, w, h);
      }
      const db::Calibration c = rc::computeCalibration(in);
      db::Library lib = db::Library::open(lib_file);
      std::int64_t id = 0;
      lib.transaction([&] {
        id = lib.addCalibration(c);
        for (auto cid : apply_to) lib.setCaptureCalibration(cid, id);
        if (apply_medium) {
          const auto m = lib.findMedium(medium);
          if (!m) throw std::runtime_error("--apply-medium: no medium '" + medium + "'");
          for (const auto& k : lib.captures(m->id))
            if (!k.calibration_id) lib.setCaptureCalibration(k.id, id);
        }
      });
      std::cout << "calibration " << id << " '" << name << "': white gains R " << c.white_rgb[0] << " G " << c.white_rgb[1]
                << " B " << c.white_rgb[2] << (c.flat_field.empty() ? "" : ", flat field") << (c.homography ? ", sheet rectified" : "")
                << "\n" << c.params_json << "\n";
      if (!rect_out.empty() && !in.markers.empty()) writeImage(rect_out, rc::applyCalibration(in.markers, c));
      return 0;
    }
    if (*calibrated) {
      db::Library lib = db::Library::open(lib_file, db::OpenMode::ReadOnly);
      writeImage(out_file, rc::calibratedCapture(lib, capture_id));
      return 0;
    }
    if (*mk) {
      rc::writeMarkerSheet(layout, out_file);
      std::cout << "capture sheet written to " << out_file << " (A4; markers " << layout.marker_mm
                << " mm, print at 100%, no 'fit to page')\n";
      return 0;
    }
    if (*sp) {
      db::Library lib = db::Library::open(lib_file);
      rc::SplitParams p;
      p.mode = mode == "grid" ? rc::SplitParams::Mode::Grid : rc::SplitParams::Mode::Components;
      p.polarity = rc::polarityFromString(polarity);
      p.find_grid = !no_grid;
      const db::Capture c = lib.capture(capture_id, false);
      const auto res = rc::splitCapture(lib, capture_id, db::roleFromString(role),
                                        prefix.empty() ? stemOf(c.original_name, capture_id) : prefix, p, layout);
      const auto& a = res.analysis;
      if (p.mode == rc::SplitParams::Mode::Components) {
        std::cout << "ink: " << rc::toString(a.polarity) << (a.alpha_mask ? ", from the alpha channel" : "");
        if (a.grid) std::cout << "; grid of " << a.grid->cells.size() << " cells (" << a.grid->horizontal << " horizontal, "
                              << a.grid->vertical << " vertical line segments), lines left out";
        else std::cout << "; no grid";
        std::cout << "\n";
      }
      auto box = [](const cv::Rect& r) {
        return std::to_string(r.x) + "," + std::to_string(r.y) + " " + std::to_string(r.width) + "x" + std::to_string(r.height);
      };
      for (std::size_t i = 0; i < res.regions.size(); ++i) {
        std::cout << "exemplar " << res.exemplar_ids[i] << " " << res.names[i] << ": region " << box(res.regions[i]);
        if (i < a.strokes.size()) {
          const auto& f = a.strokes[i];
          std::cout << ", mask " << cv::countNonZero(f.mask) << " px";
          if (f.pieces > 1) std::cout << " (" << f.pieces << " pieces joined)";
          if (f.cell >= 0) std::cout << ", cell " << f.cell + 1;
          if (f.at_edge) std::cout << "; its mask reaches the photo's edge (extraction will call it cut)";
        }
        std::cout << "\n";
      }
      for (const auto& o : a.left_out) std::cout << "left out " << box(o.box) << ": " << o.reason << "\n";
      if (a.specks) std::cout << "left out " << a.specks << " specks (tiny marks)\n";
      std::cout << res.regions.size() << " exemplars from capture " << capture_id;
      if (p.mode == rc::SplitParams::Mode::Components) std::cout << ", " << a.left_out.size() << " marks left out";
      std::cout << "\n";
      if (!overview.empty()) {
        if (p.mode != rc::SplitParams::Mode::Components) throw std::runtime_error("--overview: components mode only");
        rc::ApplyOptions o;
        o.rectify = false;
        writeImage(overview, rc::drawSplitOverview(rc::calibratedCapture(lib, capture_id, o), a, res.names));
        std::cout << "overview written to " << overview << "\n";
      }
      return 0;
    }
  } catch (const rc::CameraError& e) {
    std::cerr << "rb-capture: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "rb-capture: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
