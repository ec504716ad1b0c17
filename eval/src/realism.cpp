#include "realbrush/eval/realism.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <numeric>
#include <random>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/synthesis.hpp"
#include "study_detail.hpp"

namespace realbrush::eval {

namespace rt = realbrush::runtime;

const char* toString(Condition c) {
  switch (c) {
    case Condition::RealBrush: return "RealBrush";
    case Condition::Naive: return "naive";
    case Condition::Filter: return "filter";
    case Condition::Control: return "resampled real (control)";
  }
  return "?";
}

namespace detail {

float extentAlong(const cv::Mat& mask, cv::Point2f x, cv::Point2f side) {
  const cv::Point2f d = side - x;
  const float len = std::hypot(d.x, d.y);
  if (len < 1e-3f) return 0.f;
  const cv::Point2f u = d / len;
  float last = 0.f, miss = 0.f;
  for (float s = 0.f; s <= len * 1.25f + 2.f; s += 0.5f) {
    const int px = static_cast<int>(std::lround(x.x + u.x * s)), py = static_cast<int>(std::lround(x.y + u.y * s));
    if (px < 0 || py < 0 || px >= mask.cols || py >= mask.rows) break;
    if (mask.at<uchar>(py, px)) {
      last = s;
      miss = 0.f;
    } else if ((miss += 0.5f) > 3.f) {
      break;
    }
  }
  return last;
}

std::uint64_t hashName(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

void runTrials(const cv::Mat& real_img, const std::array<cv::Mat, 3>& candidates, const runtime::Polyline& spine,
               const TargetFrame& fr, const std::vector<const std::vector<double>*>& pool_in,
               const RealismParams& params, std::mt19937_64& rng, TargetResult& res, RealismReport& rep,
               std::array<int, kConditions>& giveaway_n) {
  const std::size_t nf = featureNames().size();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Each image is shown many times: prefiltered once.
  const cv::Mat real_pre = prefilter(real_img);
  std::array<cv::Mat, 3> cand_pre;
  for (int c = 0; c < 3; ++c)
    if (!candidates[c].empty()) cand_pre[c] = prefilter(candidates[c]);
  const auto feats = [&](const cv::Mat& a, const FrameGrid& g) {
    return strokeFeatures(straighten(a, spine, fr.half_height, fr.margin, g, true));
  };
  std::vector<const std::vector<double>*> pool = pool_in;
  const int trials = params.control_only ? 0 : params.trials_per_target;
  const int ctrials = params.control_trials > 0 ? params.control_trials : 4 * params.trials_per_target;
  const double cap = params.observer.clip_z * params.observer.clip_z;
  for (int trial = 0; trial < std::max(trials, ctrials); ++trial) {
    std::shuffle(pool.begin(), pool.end(), rng);
    const int gs = std::min<int>(std::max(3, params.guide_size), pool.size());
    std::vector<std::vector<double>> guide;
    for (int k = 0; k < gs; ++k) guide.push_back(*pool[k]);
    const Observer obs(guide, params.observer);
    const std::vector<double> real = feats(real_pre, presentationGrid(rng));
    const auto zr = obs.zScores(real);
    for (int c = 0; c < kConditions; ++c) {
      const bool control = c == static_cast<int>(Condition::Control);
      if (control ? trial >= ctrials : (trial >= trials || candidates[c].empty())) continue;
      const std::vector<double> cand =
          control ? feats(real_pre, controlGrid(rng)) : feats(cand_pre[c], presentationGrid(rng));
      // The pair is shown in a random order; the observer does not know which is real.
      const bool real_first = unit(rng) < 0.5;
      const int pick = real_first ? obs.choose(real, cand, rng) : obs.choose(cand, real, rng);
      res.correct[c].push_back((pick == 0) == real_first ? 1 : 0);
      const auto zc = obs.zScores(cand);
      for (std::size_t k = 0; k < nf; ++k) {
        const double x = std::isfinite(zc[k]) ? std::min(cap, zc[k] * zc[k]) : cap;
        const double y = std::isfinite(zr[k]) ? std::min(cap, zr[k] * zr[k]) : cap;
        rep.giveaway[c][k] += x - y;
      }
      ++giveaway_n[c];
    }
  }
}

void finishReport(RealismReport& rep, const std::array<int, kConditions>& giveaway_n, const RealismParams& params) {
  for (int c = 0; c < kConditions; ++c) {
    std::vector<std::vector<int>> per;
    for (const auto& t : rep.targets) per.push_back(t.correct[c]);
    rep.accuracy[c] = bootstrapAccuracy(per, 2000, params.seed + c);
    if (giveaway_n[c] > 0)
      for (double& g : rep.giveaway[c]) g /= giveaway_n[c];
  }
}

}  // namespace detail

const char* toString(Study s) {
  switch (s) {
    case Study::Shape: return "single stroke";
    case Study::Smear: return "smear";
    case Study::Smudge: return "smudge";
  }
  return "?";
}

std::string studyLabel(const RealismReport& r) {
  return r.study == Study::Shape ? r.medium : r.medium + " " + toString(r.study);
}

std::string studyKey(const RealismReport& r) {
  return r.study == Study::Shape ? r.medium : r.medium + "-" + toString(r.study);
}

namespace {

using detail::extentAlong;
using detail::hashName;

// What a repainted stroke shares with its target (its spine and widths): log paint width,
// log length, log width / length, turning per width, end taper. The guide pool's distance.
std::array<double, 5> shapeDescriptor(const ShapeTarget& t) {
  std::array<double, 5> d{};
  const std::vector<float>& w = t.paint_widths;
  if (w.size() < 3 || t.spine.size() < 3) return d;
  std::vector<float> ws = w;
  std::nth_element(ws.begin(), ws.begin() + ws.size() / 2, ws.end());
  const double mw = std::max(1.f, ws[ws.size() / 2]);
  const double len = std::max(1.0, runtime::polylineLength(t.spine));
  double turn = 0;
  for (std::size_t i = 1; i + 1 < t.spine.size(); ++i) {
    const cv::Point2f a = t.spine[i] - t.spine[i - 1], b = t.spine[i + 1] - t.spine[i];
    if (cv::norm(a) < 1e-3 || cv::norm(b) < 1e-3) continue;
    turn += std::abs(std::atan2(a.x * b.y - a.y * b.x, a.x * b.x + a.y * b.y));
  }
  const std::size_t e = std::max<std::size_t>(1, w.size() / 10);
  const double taper = 0.5 * (w[e] + w[w.size() - 1 - e]) / mw;
  d = {std::log(mw), std::log(len), std::log(mw / len), turn * mw / len, taper};
  return d;
}

cv::Mat placed(const rt::SynthesizedStroke& s, cv::Size size) {
  cv::Mat a = cv::Mat::zeros(size, CV_32F);
  const cv::Rect r = s.rect & cv::Rect(0, 0, size.width, size.height);
  if (!r.empty() && !s.alpha.empty()) {
    cv::Mat src = s.alpha(cv::Rect(r.x - s.rect.x, r.y - s.rect.y, r.width, r.height));
    cv::Mat q = s.Q(cv::Rect(r.x - s.rect.x, r.y - s.rect.y, r.width, r.height));
    cv::Mat dst = a(r);
    src.copyTo(dst, q);
  }
  return a;
}

}  // namespace

std::vector<ShapeTarget> loadShapeTargets(const db::Library& library, const std::string& medium, int pad) {
  const rt::MediumIndex index = rt::MediumIndex::load(library, medium);
  std::vector<ShapeTarget> out;
  for (const rt::ExemplarSummary& ex : index.exemplars()) {
    ShapeTarget t;
    t.id = ex.id;
    t.name = ex.name;
    t.paper_lightness = ex.paper_lightness;
    t.ink_lightness = ex.ink_lightness;
    try {
      const auto vrec = library.derived(ex.id, rt::derived::kVectorization);
      if (!vrec) throw std::runtime_error("no vectorization record");
      const rt::Vectorization vec = rt::derived::vectorizationFromJson(nlohmann::json::parse(vrec->json));
      const cv::Mat L = rt::derived::decodeLightness(library.derivedImage(ex.id, rt::derived::kLightness));
      const cv::Mat mask = library.derivedImage(ex.id, rt::derived::kMask);
      if (L.empty() || mask.empty() || mask.size() != L.size() || mask.type() != CV_8UC1)
        throw std::runtime_error("lightness and mask records are missing or differ in size");
      const float span = ex.paper_lightness - ex.ink_lightness;
      if (!(span > 1.f)) throw std::runtime_error("paper and ink lightness are too close");
      cv::Mat md;
      cv::dilate(mask, md, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
      cv::Mat a = (ex.paper_lightness - L) / span;
      a = cv::max(0.0, cv::min(1.0, a));
      cv::Mat mf;
      md.convertTo(mf, CV_32F, 1.0 / 255.0);
      a = a.mul(mf);
      cv::copyMakeBorder(a, t.opacity, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(0));
      cv::copyMakeBorder(mask, t.mask, pad, pad, pad, pad, cv::BORDER_CONSTANT, cv::Scalar(0));
      const cv::Point2f o(static_cast<float>(pad), static_cast<float>(pad));
      for (const rt::Sample& s : vec.samples) {
        t.spine.push_back(s.x + o);
        const float w = extentAlong(t.mask, s.x + o, s.l + o) + extentAlong(t.mask, s.x + o, s.r + o);
        t.paint_widths.push_back(std::max(1.f, w));
      }
      t.rib_widths = vec.widths();
      for (float w : t.rib_widths) t.max_rib_width = std::max(t.max_rib_width, w);
    } catch (const std::exception& e) {
      throw std::runtime_error("exemplar '" + ex.name + "' (id " + std::to_string(ex.id) + "): " + e.what());
    }
    out.push_back(std::move(t));
  }
  return out;
}

TargetFrame frameFor(const ShapeTarget& t) {
  TargetFrame f;
  f.half_height = 0.5 * t.max_rib_width * 1.3 + 6.0;
  f.margin = 0.3 * t.max_rib_width + 8.0;
  return f;
}

cv::Mat grey(const cv::Mat& opacity) {
  cv::Mat g;
  cv::Mat a = cv::max(0.0, cv::min(1.0, opacity));
  a.convertTo(g, CV_8U, -255.0 * 0.92, 255.0);
  return g;
}

RealismReport runRealism(const db::Library& library, const std::string& medium, const RealismParams& params,
                         const std::function<void(int, int)>& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  RealismReport rep;
  rep.medium = medium;
  const rt::MediumIndex full = rt::MediumIndex::load(library, medium);
  const std::vector<ShapeTarget> targets = loadShapeTargets(library, medium);
  if (targets.size() < 3)
    throw rt::IndexError("medium '" + medium + "' has " + std::to_string(targets.size()) +
                         " usable shape exemplars; the study needs at least 3");
  const std::size_t nf = featureNames().size();
  for (auto& g : rep.giveaway) g.assign(nf, 0.0);
  std::array<int, kConditions> giveaway_n{};

  // Every real stroke as a guide shows it (on its own presentation grid).
  std::vector<std::vector<double>> guide_features;
  std::vector<std::array<double, 5>> desc;
  for (const ShapeTarget& t : targets) {
    const TargetFrame fr = frameFor(t);
    std::mt19937_64 g(params.seed ^ hashName(t.name) ^ 0x9e3779b97f4a7c15ull);
    guide_features.push_back(strokeFeatures(straighten(t.opacity, t.spine, fr.half_height, fr.margin, presentationGrid(g))));
    desc.push_back(shapeDescriptor(t));
  }
  // Descriptor spreads over the library, so each counts alike in the guide pool's distance.
  std::array<double, 5> dspread{};
  for (int k = 0; k < 5; ++k) {
    double m = 0, v = 0;
    for (const auto& d : desc) m += d[k];
    m /= desc.size();
    for (const auto& d : desc) v += (d[k] - m) * (d[k] - m);
    dspread[k] = std::sqrt(v / desc.size()) + 1e-6;
  }

  const int n = params.max_targets > 0 ? std::min<int>(params.max_targets, targets.size()) : targets.size();
  for (int ti = 0; ti < n; ++ti) {
    const ShapeTarget& T = targets[ti];
    TargetResult res;
    res.name = T.name;
    std::mt19937_64 rng(params.seed ^ hashName(T.name));
    try {
      cv::Mat a_dp, a_nv, a_fl;
      if (!params.control_only) {
        const rt::MediumIndex rest = full.without(T.name);
        rt::StrokeQuery q;
        q.points = T.spine;
        q.widths = T.paint_widths;
        q.seed = params.seed;
        const cv::Rect frame(0, 0, T.opacity.cols, T.opacity.rows);
        rt::SynthesisParams sp;
        const rt::SynthesizedStroke dp = rt::synthesizeStroke(rest, q, rt::Rgb8(0, 0, 0), sp, frame);
        rt::SynthesisParams np;
        np.naive = true;
        const rt::SynthesizedStroke nv = rt::synthesizeStroke(rest, q, rt::Rgb8(0, 0, 0), np, frame);
        res.segments = static_cast<int>(dp.segments.size());
        a_dp = placed(dp, T.opacity.size());
        a_nv = placed(nv, T.opacity.size());
        a_fl = cv::Mat::zeros(T.opacity.size(), CV_32F);
        {
          std::vector<float> v;
          for (int y = 0; y < T.mask.rows; ++y)
            for (int x = 0; x < T.mask.cols; ++x)
              if (T.mask.at<uchar>(y, x)) v.push_back(T.opacity.at<float>(y, x));
          float flat = 0.5f;
          if (!v.empty()) {
            std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
            flat = v[v.size() / 2];
          }
          a_fl.setTo(flat, T.mask);
        }
      }
      std::vector<int> others;
      for (int k = 0; k < static_cast<int>(targets.size()); ++k)
        if (k != ti) others.push_back(k);
      if (params.guide_pool > 0 && params.guide_pool < static_cast<int>(others.size())) {
        const auto dist = [&](int k) {
          double s = 0;
          for (int j = 0; j < 5; ++j) s += std::pow((desc[k][j] - desc[ti][j]) / dspread[j], 2);
          return s;
        };
        std::stable_sort(others.begin(), others.end(), [&](int x, int y) { return dist(x) < dist(y); });
        others.resize(params.guide_pool);
      }
      std::vector<const std::vector<double>*> pool;
      for (int k : others) pool.push_back(&guide_features[k]);
      detail::runTrials(T.opacity, {a_dp, a_nv, a_fl}, T.spine, frameFor(T), pool, params, rng, res, rep, giveaway_n);
      if (params.keep_images && !params.control_only) {
        res.real = T.opacity;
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

cv::Mat contactSheet(const RealismReport& report, int max_width) {
  std::vector<cv::Mat> rows;
  const int gap = 8, label_h = 22;
  for (const TargetResult& t : report.targets) {
    if (t.real.empty()) continue;
    // Common framing: the bounding box of paint in any of the three.
    cv::Mat any = (t.real > 0.05f) | (t.realbrush > 0.05f) | (t.naive > 0.05f);
    cv::Rect bb = cv::boundingRect(any);
    if (bb.empty()) continue;
    bb = cv::Rect(bb.x - 6, bb.y - 6, bb.width + 12, bb.height + 12) & cv::Rect(0, 0, t.real.cols, t.real.rows);
    std::vector<cv::Mat> cells = {grey(t.real(bb)), grey(t.realbrush(bb)), grey(t.naive(bb))};
    const bool tall = bb.height > bb.width;
    if (tall)
      for (auto& c : cells) cv::rotate(c, c, cv::ROTATE_90_COUNTERCLOCKWISE);
    cv::Mat row;
    std::vector<cv::Mat> parts;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i) parts.push_back(cv::Mat(cells[i].rows, gap, CV_8U, cv::Scalar(200)));
      parts.push_back(cells[i]);
    }
    cv::hconcat(parts, row);
    const double s = std::min(1.0, double(max_width) / row.cols);
    if (s < 1.0) cv::resize(row, row, {}, s, s, cv::INTER_AREA);
    cv::Mat lab(label_h, row.cols, CV_8U, cv::Scalar(255));
    cv::putText(lab, t.name + "   real | RealBrush | naive" + (tall ? "  (turned 90 deg)" : ""), {4, 16},
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0), 1, cv::LINE_AA);
    cv::Mat block;
    cv::vconcat(lab, row, block);
    rows.push_back(block);
  }
  if (rows.empty()) return {};
  int w = 0;
  for (const auto& r : rows) w = std::max(w, r.cols);
  std::vector<cv::Mat> padded;
  for (auto& r : rows) {
    cv::Mat p;
    cv::copyMakeBorder(r, p, 0, gap, 0, w - r.cols, cv::BORDER_CONSTANT, cv::Scalar(255));
    padded.push_back(p);
  }
  cv::Mat sheet;
  cv::vconcat(padded, sheet);
  return sheet;
}

}  // namespace realbrush::eval
