#include "realbrush/eval/interaction_study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

// The one private runtime header eval/ reads: InteractionIndex has no public "without" (as
// MediumIndex::without); the hold-one-out copies the loaded index and leaves T out. A public
// InteractionIndex::without(name) would replace this include (eval/README.md, Limits).
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"
#include "realbrush/runtime/stroke_interaction.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "study_detail.hpp"

namespace realbrush::eval {

namespace rt = realbrush::runtime;

namespace {

double quantileOf(const cv::Mat& img, const cv::Mat& mask, double q) {
  std::vector<float> v;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (mask.empty() || mask.at<uchar>(y, x)) v.push_back(img.at<float>(y, x));
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

cv::Mat padded(const cv::Mat& m, int pad) {
  cv::Mat out;
  cv::copyMakeBorder(m, out, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

cv::Mat image(const db::Library& lib, std::int64_t id, const char* name) {
  if (!lib.derived(id, name)) throw std::runtime_error(std::string("no '") + name + "' record");
  return lib.derivedImage(id, name);
}

// The canvas over `rect` as CIELAB, zero (and coverage 0) where rect leaves the canvas.
void readClipped(const rt::Canvas& c, const cv::Rect& rect, cv::Mat& lab, cv::Mat& cov) {
  lab = cv::Mat::zeros(rect.size(), CV_32FC3);
  cov = cv::Mat::zeros(rect.size(), CV_8UC1);
  const cv::Rect in = rect & cv::Rect({0, 0}, c.size());
  if (in.empty()) return;
  cv::Mat l, v;
  c.read(in, l, v);
  const cv::Rect local(in.tl() - rect.tl(), in.size());
  l.copyTo(lab(local));
  v.copyTo(cov(local));
}

// Share of blue (background) pigment in the paint at each pixel of the stroke's Q: the
// canvas colour f = P + wb (blue - P) + wr (ink - P), least squares, m = wb / (wb + wr).
// The same quantity the extraction measured on the pair's photo (its unmixed densities).
cv::Mat mixOf(const rt::Canvas& canvas, const rt::SynthesizedStroke& s, rt::Lab blue) {
  cv::Mat out = cv::Mat::zeros(canvas.size(), CV_32F);
  cv::Mat lab, cov;
  readClipped(canvas, s.rect, lab, cov);
  const rt::Lab P = canvas.paper();
  const cv::Vec3d a(blue[0] - P[0], blue[1] - P[1], blue[2] - P[2]), b(s.ink[0] - P[0], s.ink[1] - P[1], s.ink[2] - P[2]);
  const double aa = a.dot(a), ab = a.dot(b), bb = b.dot(b), det = aa * bb - ab * ab;
  if (std::abs(det) < 1e-9) throw std::runtime_error("smear colours are not independent");
  for (int y = 0; y < s.rect.height; ++y)
    for (int x = 0; x < s.rect.width; ++x) {
      if (!s.Q.at<uchar>(y, x)) continue;
      const int cx = s.rect.x + x, cy = s.rect.y + y;
      if (cx < 0 || cy < 0 || cx >= out.cols || cy >= out.rows) continue;
      const cv::Vec3f f = lab.at<cv::Vec3f>(y, x);
      const cv::Vec3d d(f[0] - P[0], f[1] - P[1], f[2] - P[2]);
      const double ya = a.dot(d), yb = b.dot(d);
      const double wb = std::max(0.0, (bb * ya - ab * yb) / det), wr = std::max(0.0, (aa * yb - ab * ya) / det);
      if (wb + wr > 0.05) out.at<float>(cy, cx) = static_cast<float>(std::clamp(wb / (wb + wr), 0.0, 1.0));
    }
  return out;
}

// Opacity of the canvas's paint (ink L* 0 on white), over the whole canvas; `mask` (canvas
// frame) keeps only the footprint's pixels.
cv::Mat opacityOf(const rt::Canvas& canvas, const cv::Mat& mask) {
  cv::Mat lab, cov;
  readClipped(canvas, cv::Rect({0, 0}, canvas.size()), lab, cov);
  std::vector<cv::Mat> ch;
  cv::split(lab, ch);
  cv::Mat a = (canvas.paper()[0] - ch[0]) / std::max(1.f, canvas.paper()[0]);
  a = cv::max(0.0, cv::min(1.0, a));
  cv::Mat out = cv::Mat::zeros(a.size(), CV_32F);
  a.copyTo(out, mask);
  return out;
}

cv::Mat onCanvas(const cv::Mat& m, const cv::Rect& rect, cv::Size size) {
  cv::Mat out = cv::Mat::zeros(size, m.type());
  const cv::Rect in = rect & cv::Rect({0, 0}, size);
  if (!in.empty()) m(cv::Rect(in.tl() - rect.tl(), in.size())).copyTo(out(in));
  return out;
}

}  // namespace

std::vector<PairTarget> loadPairTargets(const db::Library& library, const std::string& medium, Study study, int pad) {
  if (study == Study::Shape) throw std::invalid_argument("loadPairTargets: a shape study has no pairs");
  const auto m = library.findMedium(medium);
  if (!m) throw rt::IndexError("unknown medium '" + medium + "' in " + library.file().string());
  const bool smudge = study == Study::Smudge;
  const rt::InteractionIndex ix = rt::InteractionIndex::load(library, medium);
  std::set<std::string> loadable;
  for (const auto& x : ix.pairs())
    if (x.smudge == smudge) loadable.insert(x.name);
  std::vector<PairTarget> out;
  for (const db::Exemplar& e : library.exemplars(m->id, smudge ? db::Role::Smudge : db::Role::Smear)) {
    if (!loadable.count(e.name)) continue;
    PairTarget t;
    t.id = e.id;
    t.name = e.name;
    try {
      namespace rd = rt::derived;
      const cv::Mat L = rd::decodeLightness(image(library, e.id, rd::kLightness));
      const cv::Mat F = image(library, e.id, rd::kForegroundMask), B = image(library, e.id, rd::kBackgroundMask);
      const cv::Mat Om = image(library, e.id, rd::kOverlap);
      cv::Mat Ps = library.derived(e.id, rd::kTrailing) ? library.derivedImage(e.id, rd::kTrailing) : cv::Mat();
      const cv::Mat op = rd::decodeUnit(image(library, e.id, smudge ? rd::kSmudgeOperator : rd::kSmearOperator));
      for (const cv::Mat* x : {&F, &B, &Om, &op})
        if (x->size() != L.size()) throw std::runtime_error("derived images differ in size");
      if (Ps.empty() || Ps.size() != L.size()) Ps = cv::Mat::zeros(L.size(), CV_8UC1);
      const auto vrec = library.derived(e.id, rd::kVectorization);
      if (!vrec) throw std::runtime_error("no vectorization record");
      const rt::Vectorization vec = rd::vectorizationFromJson(nlohmann::json::parse(vrec->json));
      // The before paint: the aligned before photo's background stroke (paper to its full
      // density), else the background mask, opaque.
      cv::Mat before;
      cv::Mat Bd;
      cv::dilate(B, Bd, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
      if (library.derived(e.id, rd::kBeforeAligned)) {
        const cv::Mat Lb = rd::decodeLightness(library.derivedImage(e.id, rd::kBeforeAligned));
        if (Lb.size() != L.size()) throw std::runtime_error("before photo differs in size");
        cv::Mat away;
        cv::dilate(F | B, away, cv::getStructuringElement(cv::MORPH_ELLIPSE, {19, 19}));
        double paper = quantileOf(Lb, ~away, 0.6);
        if (!std::isfinite(paper)) paper = quantileOf(Lb, {}, 0.98);
        const double full = quantileOf(Lb, B, 0.5);
        const double span = std::max(1.0, paper - full);
        before = (paper - Lb) / span;
        before = cv::max(0.0, cv::min(1.0, before));
        cv::Mat keep = cv::Mat::zeros(L.size(), CV_32F);
        before.copyTo(keep, Bd);
        before = keep;
      } else {
        B.convertTo(before, CV_32F, 1.0 / 255.0);
      }
      cv::Mat judged = cv::Mat::zeros(L.size(), CV_32F);
      op.copyTo(judged, F);
      const int p = pad;
      t.judged = padded(judged, p);
      t.before = padded(before, p);
      t.foreground = padded(F, p);
      t.region = padded((Om > 0) | (Ps > 0), p);
      const cv::Point2f o(static_cast<float>(p), static_cast<float>(p));
      for (const rt::Sample& s : vec.samples) {
        t.spine.push_back(s.x + o);
        const float w = detail::extentAlong(t.foreground, s.x + o, s.l + o) +
                        detail::extentAlong(t.foreground, s.x + o, s.r + o);
        t.paint_widths.push_back(std::max(1.f, w));
      }
      for (float w : vec.widths()) t.max_rib_width = std::max(t.max_rib_width, w);
    } catch (const std::exception& ex) {
      throw std::runtime_error("pair '" + e.name + "' (id " + std::to_string(e.id) + "): " + ex.what());
    }
    out.push_back(std::move(t));
  }
  return out;
}

cv::Mat smudgeToolDrag(const cv::Mat& opacity, const runtime::Polyline& path, const std::vector<float>& widths,
                       double strength, double rate) {
  if (opacity.empty() || opacity.type() != CV_32FC1) throw std::invalid_argument("smudgeToolDrag: opacity must be CV_32FC1");
  if (path.size() < 2) return opacity.clone();
  std::vector<float> w = widths;
  if (w.empty()) w.push_back(10.f);
  std::nth_element(w.begin(), w.begin() + w.size() / 2, w.end());
  const double r = std::max(2.0, 0.5 * w[w.size() / 2]);
  const int R = static_cast<int>(std::ceil(r)) + 1, n = 2 * R + 1;
  cv::Mat brush(n, n, CV_32F);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double d = std::hypot(x - R, y - R);
      const double t = std::clamp((r - d) / (0.35 * r), 0.0, 1.0);
      brush.at<float>(y, x) = static_cast<float>(strength * t * t * (3 - 2 * t));
    }
  cv::Mat img;
  cv::copyMakeBorder(opacity, img, R, R, R, R, cv::BORDER_CONSTANT, cv::Scalar(0));
  const runtime::Polyline pts = runtime::resampleBySpacing(path, std::max(1.0, 0.1 * r));
  const auto patchAt = [&](cv::Point2f p) {
    const int cx = static_cast<int>(std::lround(p.x)) + R, cy = static_cast<int>(std::lround(p.y)) + R;
    const cv::Rect rc(cx - R, cy - R, n, n);
    return rc & cv::Rect(0, 0, img.cols, img.rows);
  };
  cv::Mat carried;
  {
    const cv::Rect rc = patchAt(pts.front());
    carried = cv::Mat::zeros(n, n, CV_32F);
    if (rc.size() == cv::Size(n, n)) img(rc).copyTo(carried);
  }
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const cv::Rect rc = patchAt(pts[i]);
    if (rc.size() != cv::Size(n, n)) continue;  // off the image
    // As GIMP's smudge: the carried paint takes in what is under the brush (slightly
    // blurred), then is laid down with the brush's strength.
    cv::Mat under = img(rc);
    cv::Mat picked;
    cv::GaussianBlur(under, picked, {0, 0}, 1.0);
    carried = rate * carried + (1 - rate) * picked;
    cv::Mat laid = under + brush.mul(carried - under);
    laid.copyTo(under);
  }
  return img(cv::Rect(R, R, opacity.cols, opacity.rows)).clone();
}

RealismReport runInteractionRealism(const db::Library& library, const std::string& medium, Study study,
                                    const RealismParams& params, const std::function<void(int, int)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  RealismReport rep;
  rep.medium = medium;
  rep.study = study;
  const std::vector<PairTarget> targets = loadPairTargets(library, medium, study);
  if (targets.size() < 3)
    throw rt::IndexError("medium '" + medium + "' has " + std::to_string(targets.size()) + " usable " +
                         toString(study) + " pairs; the study needs at least 3");
  const rt::MediumIndex shapes = rt::MediumIndex::load(library, medium);
  const rt::InteractionIndex full = rt::InteractionIndex::load(library, medium);
  const std::size_t nf = featureNames().size();
  for (auto& g : rep.giveaway) g.assign(nf, 0.0);
  std::array<int, kConditions> giveaway_n{};
  const auto frameOf = [](const PairTarget& t) {
    TargetFrame f;
    f.half_height = 0.5 * t.max_rib_width * 1.3 + 6.0;
    f.margin = 0.3 * t.max_rib_width + 8.0;
    return f;
  };
  std::vector<std::vector<double>> guide_features;
  for (const PairTarget& t : targets) {
    const TargetFrame fr = frameOf(t);
    std::mt19937_64 g(params.seed ^ detail::hashName(t.name) ^ 0x9e3779b97f4a7c15ull);
    guide_features.push_back(strokeFeatures(straighten(t.judged, t.spine, fr.half_height, fr.margin, presentationGrid(g))));
  }
  const rt::Lab blue = rt::srgbToLab(rt::Rgb8(30, 40, 190)), black = rt::srgbToLab(rt::Rgb8(0, 0, 0));
  const rt::Rgb8 red(200, 30, 30);
  rt::InteractionSynthesisParams ip;
  ip.glaze = false;  // the judged quantities are read back under the cover law

  const int n = params.max_targets > 0 ? std::min<int>(params.max_targets, targets.size()) : targets.size();
  for (int ti = 0; ti < n; ++ti) {
    const PairTarget& T = targets[ti];
    TargetResult res;
    res.name = T.name;
    std::mt19937_64 rng(params.seed ^ detail::hashName(T.name));
    try {
      cv::Mat a_dp, a_nv, a_fl;
      if (!params.control_only) {
        const rt::InteractionIndex rest = full.without(T.name);
        const cv::Size size = T.judged.size();
        const cv::Rect frame({0, 0}, size);
        rt::TiledCanvas base(size, rt::Rgb8(255, 255, 255));
        const cv::Mat bq = T.before > 0.01f;
        base.composite({0, 0}, bq, T.before, study == Study::Smear ? blue : black);
        rt::StrokeQuery q;
        q.points = T.spine;
        q.widths = T.paint_widths;
        q.seed = params.seed;
        const float flat_level = static_cast<float>(
            quantileOf(T.judged, study == Study::Smear ? T.region & T.foreground : T.foreground, 0.5));
        a_fl = cv::Mat::zeros(size, CV_32F);
        if (study == Study::Smear) {
          const rt::SynthesizedStroke s = rt::synthesizeStroke(shapes, q, red, {}, frame);
          res.segments = static_cast<int>(s.segments.size());
          rt::TiledCanvas c1(base);
          rt::paintSmearing(c1, s, rest, ip);
          a_dp = mixOf(c1, s, blue);
          // Naive: a plain cross-fade. Over each overlap region the stroke takes the
          // background's colour; over its trail (the other pairs' median trail length) it fades
          // linearly back to its own.
          std::vector<float> ratios;
          for (const auto& x : rest.pairs())
            if (!x.smudge) ratios.push_back(x.trailing_ratio);
          std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
          cv::Mat lab, cov;
          readClipped(base, s.rect, lab, cov);
          const rt::InteractionReport regs = rt::findOverlapRegions(s, cov, ip, ratios.empty() ? 1.0 : ratios[ratios.size() / 2]);
          cv::Mat mix = cv::Mat::zeros(s.rect.size(), CV_32F);
          for (const rt::InteractionRegion& g : regs.regions) {
            const cv::Mat pi = g.omega | g.trailing;
            float u_end = g.u_last;
            for (int y = 0; y < pi.rows; ++y)
              for (int x = 0; x < pi.cols; ++x)
                if (pi.at<uchar>(y, x)) {
                  const int sy = g.rect.y - s.rect.y + y, sx = g.rect.x - s.rect.x + x;
                  if (sy < 0 || sx < 0 || sy >= mix.rows || sx >= mix.cols) continue;
                  const float u = s.uv.at<cv::Vec2f>(sy, sx)[0];
                  if (std::isfinite(u)) u_end = std::max(u_end, u);
                }
            const float span = std::max(1e-4f, u_end - g.u_last);
            for (int y = 0; y < pi.rows; ++y)
              for (int x = 0; x < pi.cols; ++x) {
                if (!pi.at<uchar>(y, x)) continue;
                const int sy = g.rect.y - s.rect.y + y, sx = g.rect.x - s.rect.x + x;
                if (sy < 0 || sx < 0 || sy >= mix.rows || sx >= mix.cols) continue;
                const float u = s.uv.at<cv::Vec2f>(sy, sx)[0];
                if (!std::isfinite(u)) continue;
                float& m = mix.at<float>(sy, sx);
                m = std::max(m, std::clamp(1.f - (u - g.u_last) / span, 0.f, 1.f));
              }
          }
          cv::Mat colour(s.rect.size(), CV_32FC3);
          for (int y = 0; y < colour.rows; ++y)
            for (int x = 0; x < colour.cols; ++x) {
              const float m = mix.at<float>(y, x);
              colour.at<cv::Vec3f>(y, x) = blue * m + s.ink * (1 - m);
            }
          rt::TiledCanvas c2(base);
          c2.composite(s.rect.tl(), s.Q, s.alpha, colour);
          a_nv = mixOf(c2, s, blue);
          a_fl.setTo(flat_level, T.region & T.foreground);
          if (params.keep_images) res.filter = a_fl;
        } else {
          const rt::SynthesizedStroke fp = rt::strokeFootprint(shapes, q, {}, frame);
          const cv::Mat fq = onCanvas(fp.Q, fp.rect, size);
          rt::TiledCanvas c1(base);
          rt::smudge(c1, fp, rest, ip);
          a_dp = opacityOf(c1, fq);
          const cv::Mat smudged = smudgeToolDrag(opacityOf(base, cv::Mat(size, CV_8UC1, cv::Scalar(255))), T.spine,
                                                 T.paint_widths);
          a_nv = cv::Mat::zeros(size, CV_32F);
          smudged.copyTo(a_nv, fq);
          a_fl.setTo(flat_level, T.foreground);
        }
      }
      std::vector<const std::vector<double>*> pool;
      for (int k = 0; k < static_cast<int>(targets.size()); ++k)
        if (k != ti) pool.push_back(&guide_features[k]);
      detail::runTrials(T.judged, {a_dp, a_nv, a_fl}, T.spine, frameOf(T), pool, params, rng, res, rep, giveaway_n);
      if (params.keep_images && !params.control_only) {
        res.real = T.judged;
        res.realbrush = a_dp;
        res.naive = a_nv;
        res.filter = a_fl;
      }
    } catch (const std::exception& e) {
      res.error = e.what();
    }
    rep.targets.push_back(std::move(res));
    if (progress) progress(ti + 1, n);
  }
  detail::finishReport(rep, giveaway_n, params);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace realbrush::eval
