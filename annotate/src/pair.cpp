// Crossing pairs (§4.2): F and B, Ω and Ψ, the eight polylines, smearing and smudging
// operators, the blending attenuation mask, the "before" photo and the §6.2 feature.
#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

namespace rd = runtime::derived;

namespace {

cv::Mat overrideMask(const cv::Mat& m, const cv::Rect& region, const cv::Rect& used, const char* what) {
  if (m.size() != region.size() || m.type() != CV_8UC1)
    throw ExtractError(std::string(what) + " override is not an 8-bit mask the size of the region");
  return m(cv::Rect(used.tl() - region.tl(), used.size())) != 0;
}

/// Two-pigment unmixing in optical density (Beer-Lambert: densities add), least squares
/// with non-negative amounts. Returns d_fg, d_bg relative to the reference pigments.
void unmix(const cv::Mat& colour, const cv::Vec3f& kf, const cv::Vec3f& kb, cv::Mat& df, cv::Mat& db) {
  df.create(colour.size(), CV_32FC1);
  db.create(colour.size(), CV_32FC1);
  const float aa = kf.dot(kf), ab = kf.dot(kb), bb = kb.dot(kb);
  const float det = aa * bb - ab * ab;
  for (int y = 0; y < colour.rows; ++y) {
    const cv::Vec3f* c = colour.ptr<cv::Vec3f>(y);
    float* f = df.ptr<float>(y);
    float* b = db.ptr<float>(y);
    for (int x = 0; x < colour.cols; ++x) {
      cv::Vec3f od;
      for (int k = 0; k < 3; ++k) od[k] = -std::log(std::max(c[x][k], 0.02f));
      const float pa = od.dot(kf), pb = od.dot(kb);
      float u = det > 1e-9f ? (bb * pa - ab * pb) / det : 0, v = det > 1e-9f ? (aa * pb - ab * pa) / det : 0;
      if (u < 0) { u = 0; v = std::max(0.0f, pb / bb); }
      if (v < 0) { v = 0; u = std::max(0.0f, pa / aa); }
      f[x] = u;
      b[x] = v;
    }
  }
}

double medianOf(const cv::Mat& img, const cv::Mat& sel) {
  std::vector<float> v;
  for (int y = 0; y < img.rows; ++y) {
    const float* a = img.ptr<float>(y);
    const uchar* s = sel.ptr<uchar>(y);
    for (int x = 0; x < img.cols; ++x)
      if (s[x]) v.push_back(a[x]);
  }
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// The background stroke where the foreground hides it: the visible parts near F spanned
/// by their convex hull, clipped to F (a crossing hides a straight-ish piece of B).
cv::Mat bridgeUnder(const cv::Mat& visible, const cv::Mat& F) {
  cv::Mat dist;
  cv::distanceTransform(visible, dist, cv::DIST_L2, 3);
  double maxd = 0;
  cv::minMaxLoc(dist, nullptr, &maxd);
  const int r = std::max(3, static_cast<int>(std::ceil(maxd * 1.5)));
  cv::Mat nearF;
  cv::dilate(F, nearF, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  std::vector<cv::Point> pts;
  cv::findNonZero(visible & nearF, pts);
  cv::Mat out = visible.clone();
  if (pts.size() < 3) return out;
  std::vector<cv::Point> hull;
  cv::convexHull(pts, hull);
  cv::Mat h = cv::Mat::zeros(F.size(), CV_8UC1);
  cv::fillConvexPoly(h, hull, cv::Scalar(255));
  out |= h & F;
  return out;
}

/// The band the stroke's spine sweeps at the stroke's width (from its visible part), with a
/// margin for a hand-drawn spine: the hull that bridgeUnder spans under F bulges past a
/// curved or shallow-crossing stroke, the band does not.
cv::Mat bandAlong(const cv::Mat& visible, const runtime::Polyline& spine) {
  cv::Mat dist;
  cv::distanceTransform(visible, dist, cv::DIST_L2, 3);
  std::vector<float> half;
  const runtime::Polyline dense = runtime::resampleBySpacing(spine, 2.0);
  for (const auto& q : dense) {
    const int x = cvRound(q.x), y = cvRound(q.y);
    if (x >= 0 && y >= 0 && x < dist.cols && y < dist.rows && dist.at<float>(y, x) > 0) half.push_back(dist.at<float>(y, x));
  }
  cv::Mat band = cv::Mat::zeros(visible.size(), CV_8UC1);
  if (half.size() < 5) return ~band;
  // A spine off the centre reads less than the half width: take a high quantile.
  std::sort(half.begin(), half.end());
  const float hw = half[half.size() * 9 / 10];
  const runtime::Polyline smooth = runtime::smoothPolyline(dense, 8);
  std::vector<cv::Point> pts;
  for (const auto& q : smooth) pts.emplace_back(cvRound(q.x), cvRound(q.y));
  cv::polylines(band, pts, false, cv::Scalar(255), std::max(3, static_cast<int>(std::lround(2 * hw * 1.1f))), cv::LINE_8);
  return band;
}

/// Components of `raw` that the spine runs through (no split check: F hides part of B).
cv::Mat componentsOnSpine(const cv::Mat& raw, const runtime::Polyline& spine, const char* what) {
  cv::Mat m = raw != 0;
  cv::morphologyEx(m, m, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  cv::Mat labels;
  const int n = cv::connectedComponents(m, labels, 8, CV_32S);
  std::vector<int> votes(n, 0);
  for (const auto& q : runtime::resampleBySpacing(spine, 2.0)) {
    const int x = cvRound(q.x), y = cvRound(q.y);
    if (x >= 0 && y >= 0 && x < m.cols && y < m.rows) ++votes[labels.at<int>(y, x)];
  }
  cv::Mat out = cv::Mat::zeros(m.size(), CV_8UC1);
  for (int i = 1; i < n; ++i)
    if (votes[i] >= 3) out |= labels == i;
  if (cv::countNonZero(out) == 0) throw ExtractError(std::string(what) + ": mask is empty along its spine");
  return out;
}

/// The part of the rough spine inside `mask` (grown by `tol` px): its longest inside run.
/// A smudging finger lifts while moving, so its spine runs on past the visible trail.
runtime::Polyline trimToMask(const runtime::Polyline& spine, const cv::Mat& mask, int tol) {
  cv::Mat grown;
  cv::dilate(mask, grown, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * tol + 1, 2 * tol + 1}));
  const runtime::Polyline dense = runtime::resampleBySpacing(spine, 1.0);
  runtime::Polyline best, cur;
  for (const auto& q : dense) {
    const int x = cvRound(q.x), y = cvRound(q.y);
    if (x >= 0 && y >= 0 && x < grown.cols && y < grown.rows && grown.at<uchar>(y, x)) {
      cur.push_back(q);
    } else {
      if (cur.size() > best.size()) best = cur;
      cur.clear();
    }
  }
  if (cur.size() > best.size()) best = cur;
  if (best.size() < 2 || runtime::polylineLength(best) < 4.0) return spine;
  return runtime::resampleBySpacing(best, 4.0);
}

/// Homography (a similarity) mapping the before area's pixels to the region's, by ORB
/// features + RANSAC.
std::optional<cv::Mat> registerBefore(const cv::Mat& before_gray, const cv::Mat& after_gray, int min_inliers) {
  auto orb = cv::ORB::create(3000);
  std::vector<cv::KeyPoint> ka, kb;
  cv::Mat da, dbm;
  orb->detectAndCompute(before_gray, cv::noArray(), ka, da);
  orb->detectAndCompute(after_gray, cv::noArray(), kb, dbm);
  if (ka.size() < 8 || kb.size() < 8) return std::nullopt;
  cv::BFMatcher matcher(cv::NORM_HAMMING, true);
  std::vector<cv::DMatch> matches;
  matcher.match(da, dbm, matches);
  if (matches.size() < 8) return std::nullopt;
  std::vector<cv::Point2f> pa, pb;
  for (const auto& m : matches) {
    pa.push_back(ka[m.queryIdx].pt);
    pb.push_back(kb[m.trainIdx].pt);
  }
  // A camera on a stand between two shots moves, turns a little and maybe zooms: a
  // similarity. A full homography has room to fit the features on the strokes (which the
  // smudge or smear changed) and tilted the paper by several px at the region's corners.
  cv::Mat inl;
  const cv::Mat A = cv::estimateAffinePartial2D(pa, pb, inl, cv::RANSAC, 2.0, 4000, 0.995, 20);
  if (A.empty() || cv::countNonZero(inl) < min_inliers) return std::nullopt;
  cv::Mat H = cv::Mat::eye(3, 3, CV_64F);
  A.copyTo(H(cv::Rect(0, 0, 3, 2)));
  return H;
}

/// The area of the before photo searched for the region (it may have moved a little).
cv::Rect beforeArea(const cv::Rect& region, cv::Size before) {
  const int pad = 48;
  const cv::Rect barea = cv::Rect(region.x - pad, region.y - pad, region.width + 2 * pad, region.height + 2 * pad) &
                         cv::Rect(0, 0, before.width, before.height);
  if (barea.empty()) throw ExtractError("'before' photo does not cover the region");
  return barea;
}

/// Region-frame homography from the before area's px, found by ORB + RANSAC.
std::optional<cv::Mat> registerInRegion(const cv::Mat& photo, const cv::Mat& before, const cv::Rect& region,
                                        const cv::Rect& barea, const ExtractParams& p) {
  cv::Mat gb, ga;
  cv::cvtColor(before(barea), gb, cv::COLOR_BGR2GRAY);
  cv::cvtColor(photo(region), ga, cv::COLOR_BGR2GRAY);
  return registerBefore(gb, ga, p.min_feature_matches);
}
}  // namespace

std::optional<std::array<double, 9>> registerBeforePhoto(const cv::Mat& photo_in, const cv::Mat& before_in,
                                                        const cv::Rect& region_in, const ExtractParams& p) {
  const cv::Mat photo = detail::toBgr8(photo_in), before = detail::toBgr8(before_in);
  const cv::Rect region = detail::regionIn(photo, region_in);
  const cv::Rect barea = beforeArea(region, before.size());
  const auto h = registerInRegion(photo, before, region, barea, p);
  if (!h) return std::nullopt;
  // Region px <- before-area px, to capture px <- before-photo px.
  const cv::Mat Tb = (cv::Mat_<double>(3, 3) << 1, 0, -barea.x, 0, 1, -barea.y, 0, 0, 1);
  const cv::Mat Tr = (cv::Mat_<double>(3, 3) << 1, 0, region.x, 0, 1, region.y, 0, 0, 1);
  cv::Mat Hc = Tr * (*h) * Tb;
  Hc /= Hc.at<double>(2, 2);
  std::array<double, 9> out{};
  for (int i = 0; i < 9; ++i) out[i] = Hc.at<double>(i / 3, i % 3);
  return out;
}

PairResult extractPair(const cv::Mat& photo_in, const cv::Mat& before_in, const db::Annotation& a, db::Role role,
                       const ExtractParams& p) {
  if (role == db::Role::Shape) throw ExtractError("extractPair: a shape exemplar is not a pair");
  const cv::Mat photo = detail::toBgr8(photo_in);
  const cv::Rect region = detail::regionIn(photo, a.region);
  const cv::Point2f o(region.tl());
  const runtime::Polyline fsp = detail::clipToSize(detail::shifted(a.spine, -o), region.size());
  const runtime::Polyline bsp = detail::clipToSize(detail::shifted(a.background_spine, -o), region.size());
  if (fsp.size() < 2) throw ExtractError("no foreground spine (need at least 2 points)");
  if (bsp.size() < 2) throw ExtractError("no background spine (need at least 2 points)");

  PairResult r;
  r.role = role;
  r.crop = region;
  const cv::Mat colour = flatField(photo, region, p);
  r.lightness = lightnessOf(colour);
  cv::Mat Ls;
  cv::GaussianBlur(r.lightness, Ls, cv::Size(0, 0), 0.8);
  const detail::Levels lv = detail::lightnessLevels(r.lightness, p);
  const double thr = a.mask_threshold ? *a.mask_threshold : lv.threshold;
  const cv::Mat paint = Ls < thr;

  // "Before" photo of the background stroke, aligned to this one.
  cv::Mat Lb, Cb;  // lightness and flat-fielded colour of the aligned "before" photo
  if (!before_in.empty()) {
    const cv::Mat before = detail::toBgr8(before_in);
    const cv::Rect barea = beforeArea(region, before.size());
    cv::Mat H;
    if (a.before_alignment) {
      // A person's alignment wins over the automatic one (they set it because it was wrong).
      cv::Mat Hc(3, 3, CV_64F);
      for (int i = 0; i < 9; ++i) Hc.at<double>(i / 3, i % 3) = (*a.before_alignment)[i];
      const cv::Mat Tb = (cv::Mat_<double>(3, 3) << 1, 0, barea.x, 0, 1, barea.y, 0, 0, 1);
      const cv::Mat Tr = (cv::Mat_<double>(3, 3) << 1, 0, -region.x, 0, 1, -region.y, 0, 0, 1);
      H = Tr * Hc * Tb;
    } else {
      auto h = registerInRegion(photo, before, region, barea, p);
      if (!h) throw ExtractError("'before' photo could not be aligned (too few feature matches); give a manual alignment");
      H = *h;
    }
    const cv::Mat bcol = flatField(before, barea, p);
    cv::Mat warped;
    cv::warpPerspective(bcol, warped, H, region.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    Lb = lightnessOf(warped);
    Cb = warped;
    r.before_aligned = Lb;
  }

  cv::Mat F, B;
  if (role == db::Role::Smear) {
    // Reference pigments: the reddest and the bluest paint (red absorbs blue light, blue red).
    cv::Mat redness(colour.size(), CV_32FC1);
    for (int y = 0; y < colour.rows; ++y) {
      const cv::Vec3f* c = colour.ptr<cv::Vec3f>(y);
      float* t = redness.ptr<float>(y);
      for (int x = 0; x < colour.cols; ++x) {
        const float odb = -std::log(std::max(c[x][0], 0.02f)), odr = -std::log(std::max(c[x][2], 0.02f));
        t[x] = (odb - odr) / (odb + odr + 0.05f);
      }
    }
    const cv::Mat red = paint & (redness > 0.4f), blue = paint & (redness < -0.4f);
    if (cv::countNonZero(red) < 20 || cv::countNonZero(blue) < 20)
      throw ExtractError("smear exemplar needs a red foreground over a blue background stroke");
    const cv::Vec3f kf = detail::quantileOver(colour, red, 0.5, detail::opticalDensity),
                    kb = detail::quantileOver(colour, blue, 0.5, detail::opticalDensity);
    cv::Mat dfg, dbg;
    unmix(colour, kf, kb, dfg, dbg);
    cv::GaussianBlur(dfg, dfg, cv::Size(0, 0), 0.8);
    cv::GaussianBlur(dbg, dbg, cv::Size(0, 0), 0.8);
    const cv::Mat Fraw = a.foreground_mask.empty() ? cv::Mat(dfg > p.smear_density_threshold)
                                                   : overrideMask(a.foreground_mask, a.region, region, "foreground mask");
    if (a.foreground_mask.empty()) {
      // Under the overlap the blue pigment can outweigh the red: span the red stroke across
      // the blue one (a crossing hides a straight-ish piece of F, as bridgeUnder for B).
      const cv::Mat blueish = dbg > p.smear_density_threshold;
      cv::Mat vis = Fraw & ~blueish;
      cv::morphologyEx(vis, vis, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
      cv::Mat spanned = bridgeUnder(componentsOnSpine(vis | Fraw, fsp, "foreground stroke"), blueish & paint);
      F = detail::selectStroke(spanned | Fraw, fsp, p, "foreground stroke");
    } else {
      F = detail::selectStroke(Fraw, fsp, p, "foreground stroke");
    }
    if (!a.background_mask.empty()) {
      B = detail::selectStroke(overrideMask(a.background_mask, a.region, region, "background mask"), bsp, p,
                               "background stroke");
    } else {
      cv::Mat Fgrow;
      cv::dilate(F, Fgrow, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
      const cv::Mat vis = componentsOnSpine((dbg > p.smear_density_threshold) & ~Fgrow, bsp, "background stroke");
      // Under F: the hull of what shows either side, kept to the band the spine sweeps.
      B = bridgeUnder(vis, Fgrow) & bandAlong(vis, bsp);
      B |= vis;
      cv::morphologyEx(B, B, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5}));
    }
    // Fraction of background pigment in the paint (the paper's "1 - blue", normalized).
    r.smear_operator = cv::Mat::zeros(colour.size(), CV_32FC1);
    for (int y = 0; y < colour.rows; ++y) {
      const float* f = dfg.ptr<float>(y);
      const float* b = dbg.ptr<float>(y);
      const uchar* m = F.ptr<uchar>(y);
      float* o = r.smear_operator.ptr<float>(y);
      for (int x = 0; x < colour.cols; ++x)
        if (m[x]) o[x] = b[x] / std::max(f[x] + b[x], 1e-3f);
    }
  } else {
    if (!a.background_mask.empty()) {
      B = detail::selectStroke(overrideMask(a.background_mask, a.region, region, "background mask"), bsp, p,
                               "background stroke");
    } else if (!Lb.empty()) {
      cv::Mat Lbs;
      cv::GaussianBlur(Lb, Lbs, cv::Size(0, 0), 0.8);
      const detail::Levels lb = detail::lightnessLevels(Lb, p);
      B = detail::selectStroke(Lbs < lb.threshold, bsp, p, "background stroke");
    } else {
      B = componentsOnSpine(paint, bsp, "background stroke");
    }
    if (!a.foreground_mask.empty()) {
      F = detail::selectStroke(overrideMask(a.foreground_mask, a.region, region, "foreground mask"), fsp, p,
                               "foreground stroke");
    } else {
      if (Lb.empty())
        throw ExtractError("smudge exemplar without a 'before' photo needs a foreground mask");
      // The trail's end is a person's call where they set it (the studio's footprint control).
      ExtractParams pfp = p;
      if (a.footprint_density) pfp.footprint_density = *a.footprint_density;
      const detail::Footprint fp = detail::smudgeFootprint(colour, Cb, B, fsp, pfp);
      r.pigment_law = nlohmann::json{{"law", fp.law.subtractive ? "filter" : "cover"},
                                     {"filter_residual", fp.law.filter_residual},
                                     {"cover_residual", fp.law.cover_residual},
                                     {"tint_pixels", fp.law.tint_pixels}}
                          .dump();
      const cv::Mat pieces = componentsOnSpine(fp.mask, fsp, "foreground (smudge) stroke");
      F = detail::selectStroke(pieces, fsp, p, "foreground (smudge) stroke");
    }
  }
  detail::checkNotCut(F, region, photo.size(), "foreground stroke");
  detail::checkNotCut(B, region, photo.size(), "background stroke");

  ExtractParams pf = p;
  if (role == db::Role::Smudge) {
    pf.vectorize.max_overshoot = std::max(p.vectorize.max_overshoot, p.smudge_overshoot);
    // A finger's footprint is its trail, not a stroke with a middle: its spine is not judged
    // against the footprint's medial curve (the ribs, reach and folds still are).
    pf.quality.max_spine_offset = 1e9;
  }
  // The visible mark is the stroke: vectorize the part of the rough spine that lies on it.
  const runtime::Polyline fsp_on = role == db::Role::Smudge ? trimToMask(fsp, F, 2) : fsp;
  r.foreground = detail::vectorizeStroke(F, fsp_on, pf, "foreground stroke");
  r.background = detail::vectorizeStroke(B, bsp, p, "background stroke");

  runtime::InteractionRegions ir;
  try {
    ir = runtime::interactionRegions(F, B, r.foreground.uv, p.interaction);
    r.interaction = runtime::vectorizeInteraction(ir.overlap, ir.trailing, r.foreground.uv, p.interaction);
  } catch (const runtime::GeometryError& e) {
    throw ExtractError(std::string("interaction region: ") + e.what());
  }
  r.overlap = ir.overlap;
  r.trailing = ir.trailing;

  if (role == db::Role::Smudge) {
    // Inverse intensity relative to the background stroke's full density, inside F.
    const double paper = lv.paper;
    const double full = !Lb.empty() ? medianOf(Lb, B) : medianOf(r.lightness, B & ~F);
    const double span = std::max(1.0, paper - full);
    r.smudge_operator = cv::Mat::zeros(colour.size(), CV_32FC1);
    for (int y = 0; y < colour.rows; ++y) {
      const float* l = Ls.ptr<float>(y);
      const uchar* m = F.ptr<uchar>(y);
      float* o = r.smudge_operator.ptr<float>(y);
      for (int x = 0; x < colour.cols; ++x)
        if (m[x]) o[x] = static_cast<float>(std::clamp((paper - l[x]) / span, 0.0, 1.0));
    }
    if (!a.attenuation_mask.empty()) {
      if (a.attenuation_mask.size() != a.region.size()) throw ExtractError("attenuation mask is not the size of the region");
      cv::Mat m8 = a.attenuation_mask(cv::Rect(region.tl() - a.region.tl(), region.size()));
      m8.convertTo(r.attenuation, CV_32F, m8.depth() == CV_16U ? 1.0 / 65535 : 1.0 / 255);
    } else {
      // Blur Ω's left, right and upper sides: blurring Π = Ω ∪ Ψ leaves no edge downstream.
      cv::Mat pi;
      cv::Mat(ir.overlap | ir.trailing).convertTo(pi, CV_32F, 1.0 / 255);
      cv::GaussianBlur(pi, r.attenuation, cv::Size(0, 0), p.attenuation_sigma);
      r.attenuation.setTo(0, ~r.foreground.domain);
    }
  }

  // §6.2 feature: background alpha (or the "before" intensities) and the strokes around.
  cv::Mat ch1, ch2;
  if (!Lb.empty()) {
    const double full = medianOf(Lb, B);
    ch1 = (lv.paper - Lb) / std::max(1.0, lv.paper - full);
    cv::min(cv::max(ch1, 0.0), 1.0, ch1);
  } else {
    B.convertTo(ch1, CV_32F, 1.0 / 255);
  }
  cv::Mat(F | B).convertTo(ch2, CV_32F, 1.0 / 255);
  try {
    r.feature = runtime::interactionFeature(ch1, ch2, ir.overlap, r.foreground.vectorization, p.feature_size,
                                            p.feature_padding);
  } catch (const runtime::GeometryError& e) {
    throw ExtractError(std::string("feature: ") + e.what());
  }
  return r;
}

std::vector<db::Derived> PairResult::toDerived() const {
  std::vector<db::Derived> d;
  d.push_back({rd::kCrop, {}, detail::rectJson(crop)});
  d.push_back({rd::kLightness, rd::encodeLightness(lightness), {}});
  d.push_back({rd::kMask, foreground.domain.clone(), {}});
  d.push_back({rd::kUV, rd::encodeUV(foreground.uv), {}});
  d.push_back({rd::kVectorization, {}, rd::toJson(foreground.vectorization).dump()});
  d.push_back({rd::kForegroundMask, foreground.mask.clone(), {}});
  d.push_back({rd::kBackgroundMask, background.mask.clone(), {}});
  d.push_back({rd::kBackgroundUV, rd::encodeUV(background.uv), {}});
  d.push_back({rd::kBackgroundVectorization, {}, rd::toJson(background.vectorization).dump()});
  d.push_back({rd::kOverlap, overlap.clone(), {}});
  d.push_back({rd::kTrailing, trailing.clone(), {}});
  d.push_back({rd::kInteraction, {}, rd::toJson(interaction).dump()});
  if (!smear_operator.empty()) d.push_back({rd::kSmearOperator, rd::encodeUnit(smear_operator), {}});
  if (!smudge_operator.empty()) d.push_back({rd::kSmudgeOperator, rd::encodeUnit(smudge_operator), {}});
  if (!attenuation.empty()) d.push_back({rd::kAttenuation, rd::encodeUnit(attenuation), {}});
  d.push_back({rd::kFeature, rd::encodeUnit(feature), {}});
  if (!before_aligned.empty()) d.push_back({rd::kBeforeAligned, rd::encodeLightness(before_aligned), {}});
  if (!pigment_law.empty()) d.push_back({rd::kPigmentLaw, {}, pigment_law});
  d.push_back({kQualityRecord, {},
               nlohmann::json{{"foreground", detail::qualityJson(foreground.quality)},
                              {"background", detail::qualityJson(background.quality)}}.dump()});
  return d;
}

}  // namespace realbrush::annotate
