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

#include "realbrush/runtime/export.hpp"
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
  if (in.layer > 0) s["layer"] = in.layer;  // the background: no key, as scripts without layers
  if (!in.colour_model.empty()) s["colour_model"] = in.colour_model;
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

std::size_t layerCountOf(const auto& st) { return 1 + st.paint.size(); }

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
  // Paint layers are shared until a stroke paints on one (paintEntry clones it first).
  return State{std::make_unique<runtime::TiledCanvas>(*s.canvas), s.paint, s.background, s.strokes, s.info, s.rev};
}

PaintSession::State PaintSession::copyOfCurrent() const { return copyOf(current_); }

void PaintSession::pushUndo(State s) {
  undo_.push_back(std::move(s));
  std::size_t bytes = 0;
  // Paint layers shared between snapshots are counted in each: an estimate on the safe side.
  auto bytesOf = [](const State& u) {
    std::size_t b = snapshotBytes(*u.canvas);
    for (const PaintLayer& l : u.paint) b += snapshotBytes(*l.canvas);
    return b;
  };
  for (const State& u : undo_) bytes += bytesOf(u);
  while (undo_.size() > kUndoDepth || (undo_.size() > 1 && bytes > kUndoBytes)) {
    bytes -= bytesOf(undo_.front());
    undo_.pop_front();
  }
}

json PaintSession::canvasJson() const {
  json c;
  c["width"] = size().width;
  c["height"] = size().height;
  c["background"] = background_.photo.empty() ? runtime::toHex(background_.paper)
                                              : fs::absolute(background_.photo).lexically_normal().string();
  const LayerInfo& b = current_.background;
  if (!current_.paint.empty() || !b.visible || b.opacity != 1.0f || b.name != "Background") {
    json ls = json::array();
    auto layerJson = [](const LayerInfo& l) {
      return json{{"name", l.name}, {"opacity", std::round(static_cast<double>(l.opacity) * 1000.0) / 1000.0},
                  {"visible", l.visible}};
    };
    ls.push_back(layerJson(b));
    for (const PaintLayer& l : current_.paint) ls.push_back(layerJson(l.info));
    c["layers"] = std::move(ls);
  }
  return c;
}

std::string PaintSession::paintEntry(State& st, const json& entry, const runtime::PaintOptions& options,
                                     StrokeOutcome* outcome, bool keep_no_op) const {
  const std::size_t index = st.strokes.size();
  runtime::Script one;
  try {
    // The stroke goes through the script parser, so what the app paints is exactly what the
    // saved script makes rb-paint paint (and it is refused for the same reasons).
    json canvas{{"width", size().width}, {"height", size().height}};
    if (!st.paint.empty()) canvas["layers"] = json::array();
    for (std::size_t i = 0; !st.paint.empty() && i <= st.paint.size(); ++i) canvas["layers"].push_back(json::object());
    json j{{"version", 1}, {"canvas", canvas}, {"strokes", json::array({entry})}};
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
    for (PaintLayer& l : st.paint) {  // all the paint dries
      l.canvas = std::make_shared<runtime::TiledCanvas>(*l.canvas);
      l.canvas->dry();
    }
    st.strokes.push_back(entry);
    st.info.push_back(std::move(info));
    return {};
  }
  // The layer painted on: the background (copied, to restore), or a paint layer (cloned:
  // undo snapshots share the old one, which is then the copy to restore).
  const int k = ss.layer;
  std::shared_ptr<runtime::TiledCanvas> old_layer;
  std::unique_ptr<runtime::TiledCanvas> old_background;
  std::vector<runtime::Canvas*> layers(layerCountOf(st), nullptr);
  if (k == 0) {
    old_background = std::make_unique<runtime::TiledCanvas>(*st.canvas);
  } else {
    old_layer = st.paint[k - 1].canvas;
    st.paint[k - 1].canvas = std::make_shared<runtime::TiledCanvas>(*old_layer);
    layers[k] = st.paint[k - 1].canvas.get();
  }
  layers[0] = st.canvas.get();
  const runtime::TiledCanvas& before = k == 0 ? *old_background : *old_layer;
  auto restore = [&] {
    if (k == 0) st.canvas = std::make_unique<runtime::TiledCanvas>(*old_background);
    else st.paint[k - 1].canvas = old_layer;
  };
  const runtime::TiledCanvas& target = k == 0 ? *st.canvas : *st.paint[k - 1].canvas;
  StrokeOutcome local;
  StrokeOutcome& out = outcome ? *outcome : local;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    runtime::PaintReport report = runtime::paintScript(one, *library_, layers, {}, options);
    out.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!report.strokes.empty()) {
      out.report = report.strokes.front();
      out.rect = out.report.rect;
    }
    if (out.report.skipped) {
      restore();
      if (keep_no_op) {  // rb-paint skips it with a warning and goes on: so does a script opened here
        st.strokes.push_back(entry);
        st.info.push_back(std::move(info));
        return {};
      }
      return report.warnings.empty() ? "stroke lies outside the canvas" : report.warnings.front();
    }
  } catch (const std::exception& e) {
    restore();  // a half-applied stroke must not stay
    return e.what();
  }
  const cv::Rect r = out.rect & cv::Rect(0, 0, size().width, size().height);
  info->rect = r;
  info->segments = out.report.segments;
  if (!r.empty()) info->changed = changedPixels(before, target, r);
  if (!keep_no_op && (r.empty() || cv::countNonZero(info->changed) == 0)) {
    // E.g. a finger through dry paint: it moves nothing, so it is no stroke.
    restore();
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
  StrokeInput in = input;
  in.layer = currentLayer();
  const json stroke = strokeJson(in, freshSeed());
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
    if (!layer(static_cast<std::size_t>(current_.strokes[k].value("layer", 0))).visible) continue;  // hidden: not picked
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
    if (it->strokes.size() > first || it->paint.size() != current_.paint.size()) continue;
    if (std::equal(it->strokes.begin(), it->strokes.end(), current_.strokes.begin())) st = copyOf(*it);
  }
  if (!st.canvas) {
    st = State{freshCanvas(), {}, current_.background, {}, {}, 0};
    for (const PaintLayer& l : current_.paint)
      st.paint.push_back({l.info, std::make_shared<runtime::TiledCanvas>(size(), background_.paper)});
  }
  // The layers as they are now (a snapshot may predate a rename or a new layer).
  st.background = current_.background;
  if (st.paint.size() != current_.paint.size()) {
    if (error) *error = "the layers changed since the stroke was painted; undo the layer change first";
    return false;
  }
  for (std::size_t i = 0; i < st.paint.size(); ++i) st.paint[i].info = current_.paint[i].info;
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
  const cv::Rect all(0, 0, size().width, size().height);
  current_.canvas->readWet(all, wet);
  bool any = cv::countNonZero(wet) > 0;
  for (const PaintLayer& l : current_.paint) {
    if (any) break;
    l.canvas->readWet(all, wet);
    any = cv::countNonZero(wet) > 0;
  }
  if (!any) return false;
  State before = copyOfCurrent();
  const std::string e = paintEntry(current_, json{{"tool", "dry"}}, {});
  if (!e.empty()) return false;
  current_.rev = nextRev();
  pushUndo(std::move(before));
  redo_.clear();
  return true;
}

void PaintSession::clear() {
  State fresh{freshCanvas(), {}, current_.background, {}, {}, nextRev()};
  for (const PaintLayer& l : current_.paint)  // the layers stay, emptied
    fresh.paint.push_back({l.info, std::make_shared<runtime::TiledCanvas>(size(), background_.paper)});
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

void PaintSession::savePng(const fs::path& file, int bits) const {
  if (bits != 8 && bits != 16) throw std::invalid_argument("a PNG is written with 8 or 16 bits a channel");
  const bool opaque = runtime::flattensOpaque(layerImages(current_));
  const cv::Mat image = flattened(cv::Rect({0, 0}, size()), bits == 16 ? CV_16U : CV_8U, !opaque);
  try {
    runtime::writePng(file, image);
  } catch (const runtime::ExportError& e) {
    throw std::runtime_error(e.what());
  }
}

void PaintSession::saveOra(const fs::path& file) const {
  const std::vector<runtime::LayerImage> images = layerImages(current_);
  const cv::Rect all({0, 0}, size());
  std::vector<runtime::OraLayer> layers;
  layers.push_back({current_.background.name,
                    runtime::flattenLayers({{current_.canvas.get(), 1.f, true}}, photo_bgr_, background_.paper, all,
                                           CV_8U, true),
                    current_.background.opacity, current_.background.visible});
  for (const PaintLayer& l : current_.paint)
    layers.push_back({l.info.name, runtime::paintLayerBgra(*l.canvas), l.info.opacity, l.info.visible});
  const cv::Mat merged =
      runtime::flattenLayers(images, photo_bgr_, background_.paper, all, CV_8U, !runtime::flattensOpaque(images));
  try {
    runtime::writeOpenRaster(file, layers, merged);
  } catch (const runtime::ExportError& e) {
    throw std::runtime_error(e.what());
  }
}

std::vector<runtime::LayerImage> PaintSession::layerImages(const State& st) const {
  std::vector<runtime::LayerImage> v{{st.canvas.get(), st.background.opacity, st.background.visible}};
  for (const PaintLayer& l : st.paint) v.push_back({l.canvas.get(), l.info.opacity, l.info.visible});
  return v;
}

cv::Mat PaintSession::flattened(const cv::Rect& rect, int depth, bool with_alpha) const {
  const std::vector<runtime::LayerImage> images = layerImages(current_);
  if (with_alpha || runtime::flattensOpaque(images))
    return runtime::flattenLayers(images, photo_bgr_, background_.paper, rect, depth, with_alpha);
  // Shown over white where the background is hidden or see-through.
  cv::Mat bgra = runtime::flattenLayers(images, photo_bgr_, background_.paper, rect, depth, true);
  cv::Mat f, out;
  bgra.convertTo(f, CV_32F, 1.0 / (depth == CV_16U ? 65535.0 : 255.0));
  cv::Mat ch[4];
  cv::split(f, ch);
  for (int k = 0; k < 3; ++k) ch[k] = ch[k].mul(ch[3]) + (1.0 - ch[3]);
  cv::merge(ch, 3, f);
  f.convertTo(out, depth, depth == CV_16U ? 65535.0 : 255.0);
  return out;
}

LayerInfo PaintSession::layer(std::size_t i) const {
  if (i == 0) return current_.background;
  return current_.paint.at(i - 1).info;
}

const runtime::TiledCanvas& PaintSession::layerCanvas(std::size_t i) const {
  if (i == 0) return *current_.canvas;
  return *current_.paint.at(i - 1).canvas;
}

void PaintSession::setCurrentLayer(int i) { current_layer_ = std::clamp(i, 0, static_cast<int>(layerCount()) - 1); }

bool PaintSession::editLayers(const std::function<bool(State&)>& edit) {
  State st = copyOfCurrent();
  if (!edit(st)) return false;
  st.rev = nextRev();
  pushUndo(std::move(current_));
  current_ = std::move(st);
  redo_.clear();
  return true;
}

int PaintSession::addLayer(const std::string& name, int position) {
  const int n = static_cast<int>(layerCount());
  const int at = position < 1 || position > n ? currentLayer() + 1 : position;
  std::string nm = name;
  if (nm.empty()) {
    // "Layer k" with the first k no layer has.
    for (int k = 1;; ++k) {
      nm = "Layer " + std::to_string(k);
      bool used = false;
      for (const PaintLayer& l : current_.paint) used = used || l.info.name == nm;
      if (!used) break;
    }
  }
  editLayers([&](State& st) {
    st.paint.insert(st.paint.begin() + (at - 1), PaintLayer{{nm}, std::make_shared<runtime::TiledCanvas>(size(), background_.paper)});
    for (json& e : st.strokes)
      if (e.contains("layer") && e["layer"].get<int>() >= at) e["layer"] = e["layer"].get<int>() + 1;
    return true;
  });
  current_layer_ = at;
  return at;
}

bool PaintSession::removeLayer(int i) {
  if (i < 1 || i >= static_cast<int>(layerCount())) return false;
  const bool ok = editLayers([&](State& st) {
    st.paint.erase(st.paint.begin() + (i - 1));
    // Its strokes go with it; those above it move down one. Other layers' pixels stay: a
    // stroke touched its own layer only.
    std::vector<json> strokes;
    std::vector<std::shared_ptr<const StrokeInfo>> info;
    for (std::size_t k = 0; k < st.strokes.size(); ++k) {
      json e = st.strokes[k];
      const int l = e.value("layer", 0);
      if (l == i) continue;
      if (l > i) e["layer"] = l - 1;
      strokes.push_back(std::move(e));
      info.push_back(st.info[k]);
    }
    st.strokes = std::move(strokes);
    st.info = std::move(info);
    return true;
  });
  if (ok && current_layer_ >= i) current_layer_ = std::max(0, current_layer_ - 1);
  return ok;
}

bool PaintSession::moveLayer(int from, int to) {
  const int n = static_cast<int>(layerCount());
  if (from < 1 || from >= n || to < 1 || to >= n || from == to) return false;
  const bool ok = editLayers([&](State& st) {
    PaintLayer moved = st.paint[from - 1];
    st.paint.erase(st.paint.begin() + (from - 1));
    st.paint.insert(st.paint.begin() + (to - 1), moved);
    // The index each old layer has now.
    for (json& e : st.strokes) {
      if (!e.contains("layer")) continue;
      const int l = e["layer"].get<int>();
      int m = l;
      if (l == from) m = to;
      else if (from < to && l > from && l <= to) m = l - 1;
      else if (to < from && l >= to && l < from) m = l + 1;
      e["layer"] = m;
    }
    return true;
  });
  if (ok && current_layer_ == from) current_layer_ = to;
  return ok;
}

bool PaintSession::setLayerOpacity(int i, float opacity) {
  if (i < 0 || i >= static_cast<int>(layerCount())) return false;
  // As the script saves it (0.001 steps), so the app flattens what rb-paint will.
  const float o = static_cast<float>(std::round(std::clamp(static_cast<double>(opacity), 0.0, 1.0) * 1000.0) / 1000.0);
  if (layer(i).opacity == o) return false;
  return editLayers([&](State& st) {
    (i == 0 ? st.background : st.paint[i - 1].info).opacity = o;
    return true;
  });
}

bool PaintSession::setLayerVisible(int i, bool visible) {
  if (i < 0 || i >= static_cast<int>(layerCount()) || layer(i).visible == visible) return false;
  return editLayers([&](State& st) {
    (i == 0 ? st.background : st.paint[i - 1].info).visible = visible;
    return true;
  });
}

bool PaintSession::renameLayer(int i, const std::string& name) {
  if (i < 0 || i >= static_cast<int>(layerCount()) || layer(i).name == name) return false;
  return editLayers([&](State& st) {
    (i == 0 ? st.background : st.paint[i - 1].info).name = name;
    return true;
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
  session->current_.background = {script.layers[0].name, script.layers[0].opacity, script.layers[0].visible};
  for (std::size_t i = 1; i < script.layers.size(); ++i)
    session->current_.paint.push_back(
        {{script.layers[i].name, script.layers[i].opacity, script.layers[i].visible},
         std::make_shared<runtime::TiledCanvas>(cv::Size(script.width, script.height), script.paper)});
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
