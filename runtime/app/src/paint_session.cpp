#include "realbrush/app/paint_session.hpp"

#include <algorithm>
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
  if (!in.tilt.empty() && in.tilt.size() == in.points.size()) {
    json tilt = json::array();
    for (const cv::Point2f& t : in.tilt) tilt.push_back(json::array({round2(t.x), round2(t.y)}));
    s["tilt"] = std::move(tilt);
  }
  return s;
}

// Where `after` differs from `before` over r (colour, coverage, opacity, wetness): CV_8UC1.
cv::Mat changedPixels(const runtime::TiledCanvas& before, const runtime::TiledCanvas& after, const cv::Rect& r) {
  cv::Mat lab0, cov0, lab1, cov1, op0, op1, wet0, wet1;
  before.read(r, lab0, cov0);
  after.read(r, lab1, cov1);
  before.readOpacity(r, op0);
  after.readOpacity(r, op1);
  before.readWet(r, wet0);
  after.readWet(r, wet1);
  cv::Mat d;
  cv::absdiff(lab0, lab1, d);
  cv::Mat ch[3];
  cv::split(d, ch);
  cv::Mat changed = (ch[0] > 0) | (ch[1] > 0) | (ch[2] > 0) | (cov0 != cov1) | (wet0 != wet1);
  cv::absdiff(op0, op1, d);
  changed |= d > 0;
  return changed;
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
  current_.rev = nextRev();
  saved_rev_ = current_.rev;
}

std::uint64_t PaintSession::nextRev() {
  static std::uint64_t next = 1;
  return next++;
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

PaintSession::State PaintSession::copyOf(const State& s) {
  return State{std::make_unique<runtime::TiledCanvas>(*s.canvas), s.strokes, s.info, s.rev};
}

PaintSession::State PaintSession::copyOfCurrent() const { return copyOf(current_); }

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

std::string PaintSession::paintEntry(State& st, const json& entry, const runtime::PaintOptions& options,
                                     StrokeOutcome* outcome, bool keep_no_op) const {
  const std::size_t index = st.strokes.size();
  runtime::Script one;
  try {
    // The stroke goes through the script parser, so what the app paints is exactly what the
    // saved script makes rb-paint paint (and it is refused for the same reasons).
    json j{{"version", 1}, {"canvas", {{"width", size().width}, {"height", size().height}}},
           {"strokes", json::array({entry})}};
    one = runtime::parseScript(j);
  } catch (const std::exception& e) {
    std::string m = e.what();
    // Messages name the stroke by its place in the session, as rb-paint will.
    if (m.rfind("stroke 0", 0) == 0) m = "stroke " + std::to_string(index) + m.substr(8);
    return m;
  }
  one.strokes[0].index = static_cast<int>(index);
  const runtime::ScriptStroke& ss = one.strokes[0];
  auto info = std::make_shared<StrokeInfo>();
  info->tool = ss.tool;
  info->medium = ss.medium;
  info->seed = ss.seed;
  if (ss.tool == "dry") {
    st.canvas->dry();
    st.strokes.push_back(entry);
    st.info.push_back(std::move(info));
    return {};
  }
  runtime::TiledCanvas before(*st.canvas);
  StrokeOutcome local;
  StrokeOutcome& out = outcome ? *outcome : local;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    runtime::PaintReport report = runtime::paintScript(one, *library_, *st.canvas, {}, options);
    out.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!report.strokes.empty()) {
      out.report = report.strokes.front();
      out.rect = out.report.rect;
    }
    if (out.report.skipped) {
      st.canvas = std::make_unique<runtime::TiledCanvas>(before);
      if (keep_no_op) {  // rb-paint skips it with a warning and goes on: so does a script opened here
        st.strokes.push_back(entry);
        st.info.push_back(std::move(info));
        return {};
      }
      return report.warnings.empty() ? "stroke lies outside the canvas" : report.warnings.front();
    }
  } catch (const std::exception& e) {
    st.canvas = std::make_unique<runtime::TiledCanvas>(before);  // a half-applied stroke must not stay
    return e.what();
  }
  const cv::Rect r = out.rect & cv::Rect(0, 0, size().width, size().height);
  info->rect = r;
  info->segments = out.report.segments;
  if (!r.empty()) info->changed = changedPixels(before, *st.canvas, r);
  if (!keep_no_op && (r.empty() || cv::countNonZero(info->changed) == 0)) {
    // E.g. a finger through dry paint: it moves nothing, so it is no stroke.
    st.canvas = std::make_unique<runtime::TiledCanvas>(before);
    return ss.tool == "smudge" ? "the smudge moved no paint (the paint under it is dry, or there is none)"
                               : "the stroke changed nothing";
  }
  st.strokes.push_back(entry);
  st.info.push_back(std::move(info));
  return {};
}

StrokeOutcome PaintSession::paint(const StrokeInput& input, const runtime::PaintOptions& options) {
  StrokeOutcome out;
  if (!library_) {
    out.error = "no library is open (File > Open library)";
    return out;
  }
  const json stroke = strokeJson(input, freshSeed());
  State before = copyOfCurrent();
  out.error = paintEntry(current_, stroke, options, &out);
  if (!out.error.empty()) return out;
  current_.rev = nextRev();
  pushUndo(std::move(before));
  redo_.clear();
  out.ok = true;
  return out;
}

std::uint64_t PaintSession::freshSeed() const {
  // The entry's place, as before (so a session painted straight through has seed = index),
  // unless a reroll already took that seed.
  std::uint64_t seed = current_.strokes.size();
  for (;;) {
    bool used = false;
    for (const auto& i : current_.info) used = used || (i->tool != "dry" && i->seed == seed);
    if (!used) return seed;
    seed += 1000003;  // far from the indices later strokes will take
  }
}

std::size_t PaintSession::paintedStrokeCount() const {
  std::size_t n = 0;
  for (const auto& i : current_.info) n += i->tool != "dry";
  return n;
}

int PaintSession::strokeAt(cv::Point p) const {
  for (std::size_t k = current_.info.size(); k-- > 0;) {
    const StrokeInfo& i = *current_.info[k];
    if (i.changed.empty() || !i.rect.contains(p)) continue;
    if (i.changed.at<uchar>(p.y - i.rect.y, p.x - i.rect.x)) return static_cast<int>(k);
  }
  return -1;
}

bool PaintSession::rebuild(std::vector<json> entries, std::size_t first, std::string* error) {
  if (!library_) {
    if (error) *error = "no library is open";
    return false;
  }
  // Start from the newest undo snapshot whose entries are a prefix of the new ones.
  State st;
  for (auto it = undo_.rbegin(); it != undo_.rend() && !st.canvas; ++it) {
    if (it->strokes.size() > first) continue;
    if (std::equal(it->strokes.begin(), it->strokes.end(), current_.strokes.begin())) st = copyOf(*it);
  }
  if (!st.canvas) st = State{freshCanvas(), {}, {}, 0};
  for (std::size_t i = st.strokes.size(); i < entries.size(); ++i) {
    const std::string e = paintEntry(st, entries[i], {}, nullptr, true);
    if (!e.empty()) {
      if (error) *error = e;
      return false;
    }
  }
  st.rev = nextRev();
  pushUndo(std::move(current_));
  current_ = std::move(st);
  redo_.clear();
  return true;
}

bool PaintSession::reroll(std::size_t index, std::uint64_t seed, std::string* error) {
  if (index >= current_.strokes.size() || current_.info[index]->tool == "dry") {
    if (error) *error = "no stroke " + std::to_string(index) + " to reroll";
    return false;
  }
  std::vector<json> entries = current_.strokes;
  entries[index]["seed"] = seed;
  return rebuild(std::move(entries), index, error);
}

bool PaintSession::repaintInMedium(const std::string& medium, const std::vector<std::size_t>& which,
                                   std::string* error) {
  std::vector<json> entries = current_.strokes;
  std::size_t first = entries.size();
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const bool chosen = which.empty() || std::find(which.begin(), which.end(), i) != which.end();
    if (!chosen || current_.info[i]->tool != "paint" || entries[i]["medium"] == medium) continue;
    entries[i]["medium"] = medium;
    first = std::min(first, i);
  }
  if (first == entries.size()) {
    if (error) *error = "no paint stroke to repaint in " + medium;
    return false;
  }
  return rebuild(std::move(entries), first, error);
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

bool PaintSession::dry() {
  cv::Mat wet;
  current_.canvas->readWet(cv::Rect(0, 0, size().width, size().height), wet);
  if (cv::countNonZero(wet) == 0) return false;
  State before = copyOfCurrent();
  auto info = std::make_shared<StrokeInfo>();
  info->tool = "dry";
  current_.canvas->dry();
  current_.strokes.push_back(json{{"tool", "dry"}});
  current_.info.push_back(std::move(info));
  current_.rev = nextRev();
  pushUndo(std::move(before));
  redo_.clear();
  return true;
}

void PaintSession::clear() {
  State fresh{freshCanvas(), {}, {}, nextRev()};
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
  // Entry by entry, as the app paints (the same calls rb-paint makes, stroke by stroke), so
  // every stroke's changed pixels and trace are known for picking and rerolling.
  for (std::size_t i = 0; i < script.strokes.size(); ++i) {
    json s = j["strokes"][i];
    if (script.strokes[i].tool != "dry") {
      // Seeds made explicit: strokes added later keep the saved ones' pixels whatever their place.
      s["seed"] = script.strokes[i].seed;
    }
    const std::string e = session->paintEntry(session->current_, s, {}, nullptr, true);
    if (!e.empty()) throw runtime::ScriptError(file.string() + ": " + e);
  }
  session->current_.rev = nextRev();
  session->saved_rev_ = session->current_.rev;
  return session;
}

}  // namespace realbrush::app
