#include "realbrush/annotate/overlay.hpp"

#include <cmath>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

namespace rd = runtime::derived;

namespace {

cv::Mat gray3(const cv::Mat& unit01, cv::Size size) {
  cv::Mat g8, g3;
  unit01.convertTo(g8, CV_8U, 255);
  cv::resize(g8, g8, size, 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(g8, g3, cv::COLOR_GRAY2BGR);
  return g3;
}

void label(cv::Mat& img, const std::string& text) {
  cv::putText(img, text, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, text, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

cv::Point sp(cv::Point2f p, int s) { return cv::Point(cvRound(p.x * s), cvRound(p.y * s)); }

void drawVectorization(cv::Mat& img, const runtime::Vectorization& v, int s, const cv::Scalar& spine_colour) {
  for (const auto& t : v.samples) {
    cv::line(img, sp(t.x, s), sp(t.l, s), cv::Scalar(0, 220, 255), 1, cv::LINE_AA);   // left ribs yellow
    cv::line(img, sp(t.x, s), sp(t.r, s), cv::Scalar(255, 0, 255), 1, cv::LINE_AA);   // right ribs magenta
  }
  for (size_t i = 1; i < v.samples.size(); ++i) {
    cv::line(img, sp(v.samples[i - 1].l, s), sp(v.samples[i].l, s), cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
    cv::line(img, sp(v.samples[i - 1].r, s), sp(v.samples[i].r, s), cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
    cv::line(img, sp(v.samples[i - 1].x, s), sp(v.samples[i].x, s), spine_colour, 2, cv::LINE_AA);
  }
  for (const auto& t : v.samples) cv::circle(img, sp(t.x, s), 2, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
  if (!v.samples.empty()) cv::circle(img, sp(v.samples.front().x, s), 5, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
}

/// u as hue-free red, v as green, blended over the photo inside the domain.
void tintUV(cv::Mat& img, const cv::Mat& uv, double alpha) {
  cv::Mat big;
  cv::resize(uv, big, img.size(), 0, 0, cv::INTER_NEAREST);
  for (int y = 0; y < img.rows; ++y) {
    const cv::Vec2f* q = big.ptr<cv::Vec2f>(y);
    cv::Vec3b* o = img.ptr<cv::Vec3b>(y);
    for (int x = 0; x < img.cols; ++x) {
      if (!std::isfinite(q[x][0])) continue;
      const float u = q[x][0], v = (q[x][1] + 1) / 2;
      // Iso-lines every 0.1 in u and 0.25 in v make folds and kinks visible.
      const bool iso = std::fmod(u * 10.0f, 1.0f) < 0.06f || std::fmod(v * 4.0f, 1.0f) < 0.04f;
      const cv::Vec3f c = iso ? cv::Vec3f(255, 255, 255) : cv::Vec3f(60, 255 * v, 255 * u);
      for (int k = 0; k < 3; ++k) o[x][k] = cv::saturate_cast<uchar>((1 - alpha) * o[x][k] + alpha * c[k]);
    }
  }
}

void outlineMask(cv::Mat& img, const cv::Mat& mask, int s, const cv::Scalar& colour, int thickness = 1) {
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(mask.clone(), cs, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  for (auto& c : cs)
    for (auto& p : c) p = cv::Point(p.x * s + s / 2, p.y * s + s / 2);
  cv::polylines(img, cs, true, colour, thickness, cv::LINE_AA);
}

}  // namespace

cv::Mat renderOverlay(const db::Library& lib, std::int64_t id, int s) {
  const db::Exemplar ex = lib.exemplar(id);
  if (ex.state != db::ExemplarState::Extracted && ex.state != db::ExemplarState::Suspect)
    throw ExtractError("exemplar '" + ex.name + "' is not extracted (state " + db::toString(ex.state) +
                       (ex.failure_reason.empty() ? "" : ": " + ex.failure_reason) + ")");
  auto cropRec = lib.derived(id, rd::kCrop);
  if (!cropRec) throw ExtractError("exemplar '" + ex.name + "' has no crop record");
  const auto cj = nlohmann::json::parse(cropRec->json);
  const cv::Rect crop(cj.at("x").get<int>(), cj.at("y").get<int>(), cj.at("w").get<int>(), cj.at("h").get<int>());
  const cv::Mat photo = detail::toBgr8(lib.decodeCapture(ex.capture_id));
  if ((crop & cv::Rect(0, 0, photo.cols, photo.rows)) != crop) throw ExtractError("exemplar '" + ex.name + "': crop outside its photo");
  cv::Mat base;
  cv::resize(photo(crop), base, crop.size() * s, 0, 0, cv::INTER_NEAREST);
  const cv::Size big = base.size();

  const cv::Mat uv = rd::decodeUV(lib.derivedImage(id, rd::kUV));
  const auto vec = rd::vectorizationFromJson(nlohmann::json::parse(lib.derived(id, rd::kVectorization)->json));

  cv::Mat geo = base.clone();
  tintUV(geo, uv, 0.45);
  std::vector<cv::Mat> panels;
  if (ex.role == db::Role::Shape) {
    drawVectorization(geo, vec, s, cv::Scalar(0, 0, 255));
    label(geo, ex.name + " (shape): spine, samples, ribs, outline, u,v");
    if (!ex.suspect_reason.empty()) {
      // The reason on a second line (red while suspect; accepted ones say so).
      const std::string t = (ex.state == db::ExemplarState::Suspect ? "SUSPECT: " : "accepted suspect: ") + ex.suspect_reason;
      cv::putText(geo, t, {6, 38}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
      cv::putText(geo, t, {6, 38}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 200), 1, cv::LINE_AA);
    }
    panels.push_back(geo);
  } else {
    const cv::Mat F = lib.derivedImage(id, rd::kForegroundMask), B = lib.derivedImage(id, rd::kBackgroundMask);
    const cv::Mat O = lib.derivedImage(id, rd::kOverlap), P = lib.derivedImage(id, rd::kTrailing);
    const auto bvec = rd::vectorizationFromJson(nlohmann::json::parse(lib.derived(id, rd::kBackgroundVectorization)->json));
    const auto ig = rd::interactionFromJson(nlohmann::json::parse(lib.derived(id, rd::kInteraction)->json));
    drawVectorization(geo, vec, s, cv::Scalar(0, 0, 255));
    drawVectorization(geo, bvec, s, cv::Scalar(255, 0, 0));
    label(geo, ex.name + " (" + db::toString(ex.role) + "): both strokes, u,v of F");
    panels.push_back(geo);

    cv::Mat regions = base.clone();
    outlineMask(regions, F, s, cv::Scalar(0, 0, 255), 2);
    outlineMask(regions, B, s, cv::Scalar(255, 0, 0), 2);
    cv::Mat ob, pb;
    cv::resize(O, ob, big, 0, 0, cv::INTER_NEAREST);
    cv::resize(P, pb, big, 0, 0, cv::INTER_NEAREST);
    regions.setTo(cv::Scalar(80, 200, 80), ob);   // Ω green
    regions.setTo(cv::Scalar(60, 220, 240), pb);  // Ψ yellow
    const cv::Scalar colours[8] = {{0, 255, 0},   {0, 160, 0},   {255, 128, 0}, {255, 60, 0},
                                   {255, 255, 255}, {200, 200, 200}, {200, 0, 200}, {255, 255, 0}};
    for (size_t k = 0; k < ig.polylines.size() && k < 8; ++k) {
      std::vector<cv::Point> pts;
      for (const auto& q : ig.polylines[k]) pts.push_back(sp(q, s));
      if (pts.size() >= 2) cv::polylines(regions, pts, false, colours[k], 2, cv::LINE_AA);
    }
    for (int i = 1; i <= 7; ++i) {
      cv::circle(regions, sp(ig.p[i], s), 4, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
      cv::putText(regions, "p" + std::to_string(i), sp(ig.p[i], s) + cv::Point(5, -5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
      cv::putText(regions, "p" + std::to_string(i), sp(ig.p[i], s) + cv::Point(5, -5), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    label(regions, "F red, B blue, Omega green, Psi yellow, 8 polylines, p1..p7");
    panels.push_back(regions);

    for (const char* name : {rd::kSmearOperator, rd::kSmudgeOperator, rd::kAttenuation}) {
      if (!lib.derived(id, name)) continue;
      cv::Mat op = gray3(rd::decodeUnit(lib.derivedImage(id, name)), big);
      label(op, name);
      panels.push_back(op);
    }
    if (lib.derived(id, rd::kFeature)) {
      cv::Mat f = rd::decodeUnit(lib.derivedImage(id, rd::kFeature));
      const int fs = std::max(1, big.height / f.rows);
      cv::Mat fb = gray3(f, f.size() * fs);
      cv::Mat panel(big, CV_8UC3, cv::Scalar(40, 40, 40));
      // A wide, short crop gives a panel smaller than the scaled square: show what fits.
      const cv::Rect fit(0, 0, std::min(fb.cols, panel.cols), std::min(fb.rows, panel.rows));
      fb(fit).copyTo(panel(fit));
      label(panel, "feature (ch1 over ch2)");
      panels.push_back(panel);
    }
  }
  cv::Mat L = gray3(rd::decodeLightness(lib.derivedImage(id, rd::kLightness)) / 100.0, big);
  label(L, "lightness L*");
  panels.push_back(L);

  // Two columns so wide crops stay viewable.
  const int cols = ex.role == db::Role::Shape ? 1 : 2;
  const int rows = static_cast<int>((panels.size() + cols - 1) / cols);
  cv::Mat out(rows * big.height, cols * big.width, CV_8UC3, cv::Scalar(30, 30, 30));
  for (size_t i = 0; i < panels.size(); ++i)
    panels[i].copyTo(out(cv::Rect(static_cast<int>(i % cols) * big.width, static_cast<int>(i / cols) * big.height,
                                  big.width, big.height)));
  return out;
}

}  // namespace realbrush::annotate
