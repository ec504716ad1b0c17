#include "realbrush/samples/maker.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "render.hpp"

namespace realbrush::samples {
namespace {

namespace fs = std::filesystem;
using namespace detail;

constexpr float kPi = 3.14159265f;

/// Everything about one photo size class; quick halves it.
struct Scale {
  cv::Size sheet{3000, 2000};
  cv::Size pair{2000, 1333};
  float k = 1.0f;  ///< multiplies stroke sizes
};

void writeFileAtomically(const fs::path& file, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(file.parent_path());
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(tmp.string() + ": cannot write");
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) throw Error(tmp.string() + ": write failed");
  }
  fs::rename(tmp, file);
}

void writePng(const fs::path& file, const cv::Mat& img) {
  std::vector<std::uint8_t> buf;
  // Fixed compression settings keep the bytes reproducible.
  if (!cv::imencode(".png", img, buf, {cv::IMWRITE_PNG_COMPRESSION, 6}))
    throw Error(file.string() + ": PNG encoding failed");
  writeFileAtomically(file, buf);
}

/// Pastes a box-frame image into the region frame (zeros elsewhere).
cv::Mat toRegion(const cv::Mat& boxed, const cv::Rect& box, const cv::Rect& region, int type) {
  cv::Mat out(region.size(), type, cv::Scalar(0));
  const cv::Rect both = box & region;
  if (both.area() > 0)
    boxed(both - box.tl()).copyTo(out(both - region.tl()));
  return out;
}

cv::Mat maskOf(const cv::Mat& density) {
  cv::Mat m = density > kMaskDensityThreshold;  // NaN compares false: outside stays 0
  return m;
}

cv::Rect boundsOf(const cv::Mat& mask, const cv::Rect& box) {
  cv::Rect r = cv::boundingRect(mask);
  return r + box.tl();
}

cv::Rect padded(const cv::Rect& r, int pad, const cv::Rect& limit) {
  return cv::Rect(r.x - pad, r.y - pad, r.width + 2 * pad, r.height + 2 * pad) & limit;
}

std::vector<cv::Point2f> shifted(const std::vector<cv::Point2f>& pts, cv::Point2f by) {
  std::vector<cv::Point2f> out(pts);
  for (auto& p : out) p += by;
  return out;
}

/// What a user would draw: a sparse polyline near the true spine, a little off.
std::vector<cv::Point2f> roughSpine(const StrokeSpec& st, std::mt19937& rng) {
  float meanw = 0;
  for (float w : st.width) meanw += w;
  meanw /= static_cast<float>(st.width.size());
  const float jitter = std::clamp(0.06f * meanw, 1.0f, 5.0f);
  std::normal_distribution<float> n(0, jitter);
  const int count = std::clamp(static_cast<int>(st.spine.size() / 60), 8, 24);
  std::vector<cv::Point2f> out;
  for (int i = 0; i < count; ++i) {
    const size_t k = static_cast<size_t>(std::lround((st.spine.size() - 1) * (i / double(count - 1))));
    out.push_back(st.spine[k] + cv::Point2f(n(rng), n(rng)));
  }
  return out;
}

SampleStroke strokeRecord(const StrokeSpec& st, cv::Point2f offset, std::string mask_file) {
  SampleStroke s;
  s.spine = shifted(st.spine, offset);
  s.width = st.width;
  s.mask_file = std::move(mask_file);
  return s;
}

/// Random shape-stroke parameters for the medium, fitted into `room` (sheet px).
StrokeSpec randomShapeStroke(Medium m, const cv::Rect& room, float k, bool single, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0, 1);
  for (int attempt = 0;; ++attempt) {
    SpineParams p;
    const float shrink = std::pow(0.9f, static_cast<float>(attempt));
    const float maxlen = room.width * 0.95f;
    p.length = (single ? 0.55f + 0.45f * u(rng) : 0.3f + 0.7f * u(rng)) * maxlen * shrink;
    p.width = (single ? 70 + 90 * u(rng) : 40 + 80 * u(rng)) * k * (m == Medium::Charcoal ? 0.8f : 1.0f);
    p.angle = (u(rng) - 0.5f) * (single ? 0.9f : 0.6f) + (u(rng) < 0.3f ? kPi : 0.0f);
    p.bend = (u(rng) - 0.5f) * 0.6f;
    p.s_curve = u(rng) < 0.35f ? (u(rng) - 0.5f) * 0.7f : 0.0f;
    p.start_taper = 0.04f + 0.18f * u(rng);
    p.end_taper = 0.05f + 0.35f * u(rng);
    p.tip = 0.08f + 0.35f * u(rng);
    p.pressure_var = 0.1f + 0.3f * u(rng);
    p.start = {0, 0};
    StrokeSpec st = makeStroke(p, rng);
    st.dry_end = (m == Medium::Oil && u(rng) < 0.4f);
    st.blobs = m == Medium::Oil ? static_cast<int>(u(rng) * 4) : 0;
    float maxw = 0;
    for (float w : st.width) maxw = std::max(maxw, w);
    cv::Rect b = cv::boundingRect(st.spine);
    const int grow = static_cast<int>(maxw / 2 + 8);
    b = cv::Rect(b.x - grow, b.y - grow, b.width + 2 * grow, b.height + 2 * grow);
    if ((b.width <= room.width && b.height <= room.height) || attempt > 30) {
      // Centre in the room, with a little play.
      const cv::Point2f off(room.x + (room.width - b.width) * (0.3f + 0.4f * u(rng)) - b.x,
                            room.y + (room.height - b.height) * (0.3f + 0.4f * u(rng)) - b.y);
      for (auto& q : st.spine) q += off;
      return st;
    }
  }
}

struct Writer {
  SampleManifest& manifest;
  fs::path out;
  std::uint64_t seed;
};

void addPhoto(Writer& w, const std::string& rel, const std::string& medium, const std::string& kind,
              const cv::Mat& bgr) {
  writeFileAtomically(w.out / rel, encodeJpeg(bgr));
  w.manifest.photos.push_back({rel, medium, kind, bgr.cols, bgr.rows});
}

void writeSidecar(Writer& w, const std::string& photo_rel, size_t first_exemplar) {
  SampleManifest side;
  side.seed = w.manifest.seed;
  side.media = w.manifest.media;
  for (const auto& p : w.manifest.photos)
    if (p.file == photo_rel) side.photos.push_back(p);
  side.exemplars.assign(w.manifest.exemplars.begin() + static_cast<long>(first_exemplar),
                        w.manifest.exemplars.end());
  const fs::path json = (w.out / photo_rel).replace_extension(".json");
  writeManifest(side, json);
}

/// One sheet with `count` isolated strokes laid out in a grid (count 1: a single big one).
void makeShapeSheet(Writer& w, Medium m, const Scale& sc, int sheet_index, int count, int& shape_index) {
  const std::string med = mediumName(m);
  const std::string stem = (count == 1 ? "single-" : "shapes-") + std::to_string(100 + sheet_index).substr(1);
  std::mt19937 rng(static_cast<std::uint32_t>(itemSeed(w.seed, med + "/" + stem)));
  const cv::Size size = sc.sheet;
  Paper paper = makePaper(size, itemSeed(w.seed, med + "/" + stem + "/paper"));
  const int cols = count == 1 ? 1 : 2, rows = count == 1 ? 1 : (count + 1) / 2;
  const int edge = static_cast<int>(110 * sc.k);  // strokes stay clear of the photo edge
  const int gap = static_cast<int>(60 * sc.k);    // and of each other's regions
  const int cw = (size.width - 2 * edge) / cols, ch = (size.height - 2 * edge) / rows;
  const size_t first = w.manifest.exemplars.size();
  const std::string photo_rel = med + "/" + stem + ".jpg";
  for (int c = 0; c < count; ++c) {
    const cv::Rect cell(edge + (c % cols) * cw, edge + (c / cols) * ch, cw, ch);
    const cv::Rect room(cell.x + gap / 2, cell.y + gap / 2, cell.width - gap, cell.height - gap);
    StrokeSpec st = randomShapeStroke(m, room, sc.k, count == 1, rng);
    const StrokeField f = computeField(st, size, 6);
    cv::Mat height;
    const cv::Mat dens = strokeDensity(st, f, m, paper, m == Medium::Oil ? &height : nullptr);
    const cv::Vec3f colour = shapeColour(m, rng);
    if (isColourMedium(m)) {
      const cv::Vec3f second = secondColour(m, rng);
      compositeLayer(paper, f.box, dens, m, colour, second, colourMix(st, f, m));
    } else {
      compositeLayer(paper, f.box, dens, m, colour, {}, {}, height);
    }

    SampleExemplar e;
    e.name = med + "-shape-" + std::to_string(100 + shape_index).substr(1);
    ++shape_index;
    e.medium = med;
    e.role = "shape";
    e.photo_file = photo_rel;
    const cv::Mat mask = maskOf(dens);
    e.region = padded(boundsOf(mask, f.box), static_cast<int>(24 * sc.k), cell);
    e.rough_spine = roughSpine(st, rng);
    e.foreground = strokeRecord(st, {0, 0}, med + "/gt/" + e.name + "-mask.png");
    writePng(w.out / e.foreground.mask_file, toRegion(mask, f.box, e.region, CV_8U));
    w.manifest.exemplars.push_back(std::move(e));
  }
  std::mt19937 cam_rng(static_cast<std::uint32_t>(itemSeed(w.seed, med + "/" + stem + "/camera")));
  addPhoto(w, photo_rel, med, "shapes",
           photograph(paper, cv::Rect({0, 0}, size), randomCamera(cam_rng), itemSeed(w.seed, photo_rel)));
  writeSidecar(w, photo_rel, first);
}

/// A crossing pair: the blue background stroke, then (smear) a red stroke or (smudge) a clean
/// tool dragged across it. Writes the "after" photo, the "before" photo and the ground truth.
void makePair(Writer& w, Medium m, const Scale& sc, bool smear, int index, int count) {
  const std::string med = mediumName(m);
  const std::string role = smear ? "smear" : "smudge";
  const std::string stem = role + "-" + std::to_string(100 + index).substr(1);
  std::mt19937 rng(static_cast<std::uint32_t>(itemSeed(w.seed, med + "/" + stem)));
  std::uniform_real_distribution<float> u(0, 1);
  const int margin = 8;  // the sheet is a little larger than the frame: the camera moves
  const cv::Size frame = sc.pair;
  const cv::Size sheet(frame.width + 2 * margin, frame.height + 2 * margin);
  const float k = sc.k;
  const cv::Rect frame_rect(0, 0, frame.width, frame.height);
  const int edge = static_cast<int>(90 * k);

  // Crossing angles spread evenly over 30..150 degrees, jittered.
  const float theta_deg = 30 + 120 * (index + u(rng)) / count;
  const float theta = theta_deg * kPi / 180;

  // How far the tool carries pigment: a smudge path ends about where its trail has faded.
  const float smudge_decay = (60 + 80 * u(rng)) * k;
  StrokeSpec blue, tool;
  for (int attempt = 0;; ++attempt) {
    const float shrink = std::pow(0.92f, static_cast<float>(attempt));
    SpineParams bp;
    bp.length = (620 + 300 * u(rng)) * k * shrink;
    bp.width = (55 + 60 * u(rng)) * k * (m == Medium::Charcoal ? 0.85f : 1.0f);
    bp.angle = u(rng) * 2 * kPi;
    bp.bend = (u(rng) - 0.5f) * 0.15f;
    bp.start_taper = 0.05f + 0.1f * u(rng);
    bp.end_taper = 0.1f + 0.15f * u(rng);
    bp.tip = 0.35f + 0.3f * u(rng);
    bp.pressure_var = 0.1f;
    bp.start = {0, 0};
    blue = makeStroke(bp, rng);
    const size_t xi = static_cast<size_t>((0.4f + 0.2f * u(rng)) * (blue.spine.size() - 1));
    const cv::Point2f X = blue.spine[xi];
    const cv::Point2f bt = blue.spine[std::min(xi + 3, blue.spine.size() - 1)] - blue.spine[xi - 3];
    const float bdir = std::atan2(bt.y, bt.x);
    const float sign = u(rng) < 0.5f ? 1.0f : -1.0f;
    const float tdir = bdir + sign * theta;
    const float hwb = blue.width[xi] / 2;

    SpineParams tp;
    tp.width = bp.width * (smear ? 0.55f + 1.0f * u(rng) : 0.5f + 0.7f * u(rng));
    const float s = std::max(0.3f, std::sin(theta));
    const float overlap = 2 * hwb / s + tp.width / std::max(0.4f, std::tan(std::min(theta, kPi - theta)));
    const float before = smear ? hwb / s + (60 + 120 * u(rng)) * k : hwb / s + 0.4f * tp.width;
    const float trailing = smear ? (260 + 260 * u(rng)) * k : (2.0f + 0.8f * u(rng)) * smudge_decay;
    tp.length = (before + overlap * 0.5f + trailing);
    tp.angle = tdir;
    tp.start = X - before * cv::Point2f(std::cos(tdir), std::sin(tdir));
    tp.bend = (u(rng) - 0.5f) * 0.08f;
    tp.start_taper = smear ? 0.04f : 0.02f;
    tp.end_taper = smear ? 0.15f + 0.2f * u(rng) : 0.35f;
    tp.tip = smear ? 0.3f : 0.45f;
    tp.pressure_var = 0.1f;
    tool = makeStroke(tp, rng);
    tool.blobs = (smear && m == Medium::Oil) ? 1 + static_cast<int>(u(rng) * 2) : 0;

    std::vector<cv::Point2f> all = blue.spine;
    all.insert(all.end(), tool.spine.begin(), tool.spine.end());
    cv::Rect b = cv::boundingRect(all);
    const int grow = static_cast<int>(std::max(bp.width, tp.width) / 2 + 10);
    b = cv::Rect(b.x - grow, b.y - grow, b.width + 2 * grow, b.height + 2 * grow);
    if ((b.width <= frame.width - 2 * edge && b.height <= frame.height - 2 * edge) || attempt > 40) {
      const cv::Point2f off(margin + edge + (frame.width - 2 * edge - b.width) * (0.3f + 0.4f * u(rng)) - b.x,
                            margin + edge + (frame.height - 2 * edge - b.height) * (0.3f + 0.4f * u(rng)) - b.y);
      for (auto& q : blue.spine) q += off;
      for (auto& q : tool.spine) q += off;
      break;
    }
  }

  Paper paper = makePaper(sheet, itemSeed(w.seed, med + "/" + stem + "/paper"));
  const StrokeField bf = computeField(blue, sheet, 6);
  const cv::Mat bdens = strokeDensity(blue, bf, m, paper);
  const StrokeField tf = computeField(tool, sheet, 6);

  // Before: the blue stroke alone, photographed from a camera position a few px away.
  Paper before = paper;
  before.rgb = paper.rgb.clone();
  compositeLayer(before, bf.box, bdens, m, blueColour(m));
  std::uniform_int_distribution<int> shift(-4, 4);
  const cv::Point shift_px(shift(rng), shift(rng));
  std::mt19937 cam_rng(static_cast<std::uint32_t>(itemSeed(w.seed, med + "/" + stem + "/camera")));
  const CameraLook cam = randomCamera(cam_rng);
  const std::string photo_rel = med + "/" + stem + ".jpg";
  const std::string before_rel = med + "/" + stem + "-before.jpg";
  // before px + shift = after px: the before frame starts `shift` further into the sheet.
  const CameraLook cam_before = cam;  // same tripod, same lamp
  addPhoto(w, before_rel, med, "before",
           photograph(before, cv::Rect(margin + shift_px.x, margin + shift_px.y, frame.width, frame.height),
                      cam_before, itemSeed(w.seed, before_rel)));

  // After: the tool drags blue pigment along its own direction.
  DragParams dp;
  if (smear) {
    dp.pickup = m == Medium::Oil ? 0.75f : 0.6f;
    dp.decay_px = (m == Medium::Oil ? 70 + 90 * u(rng) : 120 + 120 * u(rng)) * k;
    dp.keep = m == Medium::Oil ? 0.65f : 0.5f;
    dp.lane_var = m == Medium::Oil ? 0.6f : 0.25f;
  } else {
    dp.pickup = m == Medium::Charcoal ? 0.35f : 0.4f;
    dp.decay_px = smudge_decay;
    dp.lane_var = m == Medium::Oil ? 0.45f : 0.2f;
    dp.soft_edge = 0.35f;
    dp.smooth = m != Medium::Oil;  // finger or stump; oil is smudged with a dry brush
  }
  const Drag drag = dragBackground(tool, tf, bdens, bf.box, dp, itemSeed(w.seed, med + "/" + stem + "/drag"));

  // Background density after the pass, over the blue box, plus the tool's box for smudges.
  const cv::Rect work = bf.box | tf.box;
  cv::Mat after_bg(work.size(), CV_32F, cv::Scalar(0));
  bdens.copyTo(after_bg(bf.box - work.tl()));
  cv::Mat tool_dens;
  cv::Mat height;
  if (smear) tool_dens = strokeDensity(tool, tf, m, paper, m == Medium::Oil ? &height : nullptr);
  for (int y = 0; y < tf.box.height; ++y)
    for (int x = 0; x < tf.box.width; ++x) {
      const float r = drag.remaining.at<float>(y, x);
      if (!std::isfinite(r)) continue;
      const float hw = tf.hw.at<float>(y, x), d = std::abs(tf.d.at<float>(y, x));
      if (d > hw) continue;
      // Smear: only where the red stroke really laid paint does it lift blue.
      if (smear && tool_dens.at<float>(y, x) <= 0) continue;
      after_bg.at<float>(y + tf.box.y - work.y, x + tf.box.x - work.x) = r;
    }
  Paper after = paper;
  after.rgb = paper.rgb.clone();
  compositeLayer(after, work, after_bg, m, blueColour(m));
  if (smear) compositeLayer(after, tf.box, tool_dens, m, redColour(m), blueColour(m), drag.carried, height);
  addPhoto(w, photo_rel, med, "pair",
           photograph(after, cv::Rect(margin, margin, frame.width, frame.height), cam,
                      itemSeed(w.seed, photo_rel)));

  // Ground truth, in after-photo px (sheet px - margin).
  const cv::Point off(-margin, -margin);
  cv::Mat fmask;
  if (smear) {
    fmask = maskOf(tool_dens);
  } else {
    // The smudge mark: where the tool passed and pigment is left (it started near the blue).
    cv::Mat after_in_tool = after_bg(tf.box - work.tl());
    cv::Mat inside(tf.box.size(), CV_8U, cv::Scalar(0));
    for (int y = 0; y < tf.box.height; ++y)
      for (int x = 0; x < tf.box.width; ++x) {
        const float hw = tf.hw.at<float>(y, x), d = tf.d.at<float>(y, x);
        inside.at<std::uint8_t>(y, x) = (std::isfinite(d) && std::abs(d) <= hw) ? 255 : 0;
      }
    fmask = inside & maskOf(after_in_tool);
  }
  const cv::Mat bmask = maskOf(bdens);
  const cv::Rect fbox = tf.box + off, bbox = bf.box + off;
  const cv::Rect region = padded(boundsOf(fmask, fbox) | boundsOf(bmask, bbox),
                                 static_cast<int>(30 * k), frame_rect);

  SampleExemplar e;
  e.name = med + "-" + stem;
  e.medium = med;
  e.role = role;
  e.photo_file = photo_rel;
  e.before_photo_file = before_rel;
  e.before_shift = cv::Point2f(static_cast<float>(shift_px.x), static_cast<float>(shift_px.y));
  e.region = region;
  e.crossing_angle_deg = theta_deg;
  e.rough_spine = shifted(roughSpine(tool, rng), cv::Point2f(off));
  e.rough_background_spine = shifted(roughSpine(blue, rng), cv::Point2f(off));
  e.foreground = strokeRecord(tool, cv::Point2f(off), med + "/gt/" + e.name + "-F.png");
  e.background = strokeRecord(blue, cv::Point2f(off), med + "/gt/" + e.name + "-B.png");
  const cv::Mat F = toRegion(fmask, fbox, region, CV_8U);
  writePng(w.out / e.foreground.mask_file, F);
  writePng(w.out / e.background.mask_file, toRegion(bmask, bbox, region, CV_8U));
  cv::Mat op;
  if (smear) {
    op = toRegion(drag.carried, fbox, region, CV_32F);
  } else {
    cv::Mat a = after_bg(tf.box - work.tl()).clone();
    op = toRegion(a, fbox, region, CV_32F);
  }
  cv::Mat op16;
  op = cv::min(cv::max(op, 0.0f), 1.0f);
  op.setTo(0, F == 0);
  op.convertTo(op16, CV_16U, 65535.0);
  if (smear) {
    e.smear_operator_file = med + "/gt/" + e.name + "-smear.png";
    writePng(w.out / e.smear_operator_file, op16);
  } else {
    e.smudge_operator_file = med + "/gt/" + e.name + "-smudge.png";
    writePng(w.out / e.smudge_operator_file, op16);
  }
  const size_t first = w.manifest.exemplars.size();
  w.manifest.exemplars.push_back(std::move(e));
  writeSidecar(w, photo_rel, first);
}

}  // namespace

SampleManifest makeSamples(const MakeOptions& opts) {
  if (opts.out.empty()) throw Error("rb-samples make: no output directory given");
  std::vector<Medium> media;
  for (const auto& name : opts.media) {
    try {
      media.push_back(mediumFromName(name));
    } catch (const std::invalid_argument& e) {
      throw Error(std::string("rb-samples make: ") + e.what());
    }
  }
  if (media.empty()) throw Error("rb-samples make: no media given");
  fs::create_directories(opts.out);
  // A stale manifest would describe files this run is about to replace.
  fs::remove(opts.out / "manifest.json");

  SampleManifest manifest;
  manifest.dir = opts.out;
  manifest.seed = opts.seed;
  for (Medium m : media) manifest.media.push_back(mediumName(m));
  Writer w{manifest, opts.out, opts.seed};
  Scale sc;
  if (opts.quick) sc = {{1500, 1000}, {1000, 667}, 0.5f};

  for (Medium m : media) {
    int shape = 0;
    const int sheets = opts.quick ? 1 : 3, singles = opts.quick ? 0 : 6;
    for (int i = 0; i < sheets; ++i) makeShapeSheet(w, m, sc, i, 6, shape);
    for (int i = 0; i < singles; ++i) makeShapeSheet(w, m, sc, i, 1, shape);
    const int smears = isWet(m) && !isColourMedium(m) ? (opts.quick ? 2 : kSmearPairsPerWetMedium) : 0;
    const int smudges = isColourMedium(m) ? 0 : opts.quick ? 2 : kSmudgePairsPerMedium;
    for (int i = 0; i < smears; ++i) makePair(w, m, sc, true, i, smears);
    for (int i = 0; i < smudges; ++i) makePair(w, m, sc, false, i, smudges);
  }
  writeManifest(manifest, opts.out / "manifest.json");
  return manifest;
}

}  // namespace realbrush::samples
