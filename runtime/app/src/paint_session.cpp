#include "realbrush/app/paint_session.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/runtime/script.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace realbrush::app {

namespace {

// Coordinates are written to 0.01 px: exact in JSON both ways, and the app paints from the
// very numbers it saves (rb-paint reads them back into the same floats).
double round2(double v) { return std::round(v * 100.0) / 100.0; }
double round3(double v) { return std::round(v * 1000.0) / 1000.0; }

// Bytes a TiledCanvas copy holds per allocated pixel: Lab float x3, coverage, opacity float, wet.
constexpr std::size_t kBytesPerPixel = 12 + 1 + 4 + 1;

std::size_t snapshotBytes(const runtime::TiledCanvas& c) {
  return c.allocatedTiles() * runtime::TiledCanvas::kTileSize * runtime::TiledCanvas::kTileSize * kBytesPerPixel;
}

json strokeJson(const StrokeInput& in, std::uint64_t seed) {
  json s;
  s["medium"] = in.medium;
  s["tool"] = in.tool;
  if (in.tool != "smudge") {
    s["color"] = runtime::toHex(in.color);
    s["smear"] = in.smear;
  }
  s["seed"] = seed;
  s["width"] = std::round(static_cast<double>(in.width) * 10.0) / 10.0;
  const bool with_pressure = !in.pressure.empty() && in.pressure.size() == in.points.size();
  json pts = json::array();
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    json p = json::array({round2(in.points[i].x), round2(in.points[i].y)});
    if (with_pressure) p.push_back(round3(std::clamp(static_cast<double>(in.pressure[i]), 0.0, 1.0)));
    pts.push_back(std::move(p));
  }
  s["points"] = std::move(pts);
  return s;
}

}  // namespace

void writeAtomically(const fs::path& file, const std::function<bool(const fs::path&)>& write) {
  const fs::path tmp = file.parent_path() / ("." + file.stem().string() + ".tmp-" + std::to_string(::getpid()) +
                                             file.extension().string());
  bool ok = false;
  try {
    ok = write(tmp);
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error(file.string() + ": cannot write (" + e.what() + ")");
  }
  if (!ok) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error(file.string() + ": cannot write (is the folder there and writable?)");
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw std::runtime_error(file.string() + ": cannot replace (" + ec.message() + ")");
  }
}

PaintSession::PaintSession(cv::Size size, Background background) : background_(std::move(background)) {
  if (!background_.photo.empty()) {
    // As rb-paint: read as BGR, resized to the canvas with area averaging.
    const cv::Mat photo = cv::imread(background_.photo.string(), cv::IMREAD_COLOR);
    if (photo.empty()) throw std::runtime_error(background_.photo.string() + ": cannot read the background photo");
    cv::resize(photo, photo_bgr_, size, 0, 0, cv::INTER_AREA);
  }
  current_.canvas = photo_bgr_.empty() ? std::make_unique<runtime::TiledCanvas>(size, background_.paper)
                                       : std::make_unique<runtime::TiledCanvas>(size, photo_bgr_);
}

PaintSession::~PaintSession() = default;

void PaintSession::setLibrary(std::shared_ptr<runtime::LibraryIndex> library, fs::path file) {
  library_ = std::move(library);
  library_file_ = std::move(file);
}

std::unique_ptr<runtime::TiledCanvas> PaintSession::freshCanvas() const {
  const cv::Size sz = size();
  return photo_bgr_.empty() ? std::make_unique<runtime::TiledCanvas>(sz, background_.paper)
                            : std::make_unique<runtime::TiledCanvas>(sz, photo_bgr_);
}

PaintSession::State PaintSession::copyOfCurrent() const {
  return State{std::make_unique<runtime::TiledCanvas>(*current_.canvas), current_.strokes};
}

void PaintSession::pushUndo(State s) {
  undo_.push_back(std::move(s));
  std::size_t bytes = 0;
  for (const State& u : undo_) bytes += snapshotBytes(*u.canvas);
  while (undo_.size() > kUndoDepth || (undo_.size() > 1 && bytes > kUndoBytes)) {
    bytes -= snapshotBytes(*undo_.front().canvas);
    undo_.pop_front();
  }
}

json PaintSession::canvasJson() const {
  json c;
  c["width"] = size().width;
  c["height"] = size().height;
  c["background"] = background_.photo.empty() ? runtime::toHex(background_.paper)
                                              : fs::absolute(background_.photo).lexically_normal().string();
  return c;
}

StrokeOutcome PaintSession::paint(const StrokeInput& input, const runtime::PaintOptions& options) {
  StrokeOutcome out;
  if (!library_) {
    out.error = "no library is open (File > Open library)";
    return out;
  }
  const std::uint64_t seed = current_.strokes.size();
  json stroke = strokeJson(input, seed);
  runtime::Script one;
  try {
    // The stroke goes through the script parser, so what the app paints is exactly what the
    // saved script makes rb-paint paint (and it is refused for the same reasons).
    json j{{"version", 1}, {"canvas", {{"width", size().width}, {"height", size().height}}},
           {"strokes", json::array({stroke})}};
    one = runtime::parseScript(j);
  } catch (const std::exception& e) {
    out.error = e.what();
    return out;
  }
  // Messages name the stroke by its place in the session, as rb-paint will.
  one.strokes[0].index = static_cast<int>(seed);
  State before = copyOfCurrent();
  const auto t0 = std::chrono::steady_clock::now();
  try {
    runtime::PaintReport report = runtime::paintScript(one, *library_, *current_.canvas, {}, options);
    out.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!report.strokes.empty()) {
      out.report = report.strokes.front();
      out.rect = out.report.rect;
    }
    if (out.report.skipped) {
      out.error = report.warnings.empty() ? "stroke lies outside the canvas" : report.warnings.front();
      current_.canvas = std::move(before.canvas);
      return out;
    }
  } catch (const std::exception& e) {
    current_.canvas = std::move(before.canvas);  // a half-applied stroke must not stay
    out.error = e.what();
    return out;
  }
  current_.strokes.push_back(std::move(stroke));
  pushUndo(std::move(before));
  redo_.clear();
  out.ok = true;
  return out;
}

bool PaintSession::undo() {
  if (undo_.empty()) return false;
  redo_.push_back(std::move(current_));
  current_ = std::move(undo_.back());
  undo_.pop_back();
  return true;
}

bool PaintSession::redo() {
  if (redo_.empty()) return false;
  undo_.push_back(std::move(current_));
  current_ = std::move(redo_.back());
  redo_.pop_back();
  return true;
}

void PaintSession::dry() {
  State before = copyOfCurrent();
  current_.canvas->dry();
  current_.strokes.push_back(json{{"tool", "dry"}});
  pushUndo(std::move(before));
  redo_.clear();
}

void PaintSession::clear() {
  State fresh{freshCanvas(), {}};
  pushUndo(std::move(current_));
  current_ = std::move(fresh);
  redo_.clear();
}

json PaintSession::script() const {
  json j;
  j["version"] = 1;
  j["canvas"] = canvasJson();
  if (!library_file_.empty()) j["library"] = fs::absolute(library_file_).lexically_normal().string();
  j["strokes"] = json::array();
  for (const json& s : current_.strokes) j["strokes"].push_back(s);
  return j;
}

void PaintSession::saveScript(const fs::path& file) const {
  const std::string text = script().dump(1) + "\n";
  writeAtomically(file, [&](const fs::path& p) {
    std::ofstream o(p, std::ios::binary);
    o << text;
    o.close();
    return static_cast<bool>(o);
  });
}

void PaintSession::savePng(const fs::path& file) const {
  const cv::Mat image = current_.canvas->toBgr();
  fs::path target = file;
  writeAtomically(target, [&](const fs::path& p) {
    // imwrite picks the encoder by extension; the temp file keeps the target's.
    return cv::imwrite(p.string(), image);
  });
}

std::unique_ptr<PaintSession> PaintSession::fromScript(const fs::path& file,
                                                       std::shared_ptr<runtime::LibraryIndex> library,
                                                       fs::path library_file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw runtime::ScriptError(file.string() + ": not JSON (" + e.what() + ")");
  }
  runtime::Script script;
  try {
    script = runtime::parseScript(j, file.parent_path());
  } catch (const std::exception& e) {
    throw runtime::ScriptError(file.string() + ": " + e.what());
  }
  Background bg;
  bg.paper = script.paper;
  bg.photo = script.background_photo;
  auto session = std::make_unique<PaintSession>(cv::Size(script.width, script.height), bg);
  session->setLibrary(std::move(library), std::move(library_file));
  if (!session->library_) throw std::runtime_error("no library is open to paint " + file.string() + " with");
  try {
    runtime::paintScript(script, *session->library_, *session->current_.canvas);
  } catch (const std::exception& e) {
    throw runtime::ScriptError(file.string() + ": " + e.what());
  }
  // Seeds made explicit: strokes added later keep the saved ones' pixels whatever their place.
  for (std::size_t i = 0; i < script.strokes.size(); ++i) {
    json s = j["strokes"][i];
    if (script.strokes[i].tool != "dry") s["seed"] = script.strokes[i].seed;
    session->current_.strokes.push_back(std::move(s));
  }
  return session;
}

}  // namespace realbrush::app
