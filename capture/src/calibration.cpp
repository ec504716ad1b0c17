// White reference, flat field and the stored calibration record.
#include "realbrush/capture/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/capture/import.hpp"

namespace realbrush::capture {
namespace {

double fullScale(int depth) {
  switch (depth) {
    case CV_8U: return 255.0;
    case CV_16U: return 65535.0;
    default: return 1.0;
  }
}

cv::Mat toFloat3(const cv::Mat& img) {
  if (img.empty()) throw std::invalid_argument("calibration: empty image");
  cv::Mat f;
  img.convertTo(f, CV_32F, 1.0 / fullScale(img.depth()));
  if (f.channels() == 1) cv::cvtColor(f, f, cv::COLOR_GRAY2BGR);
  else if (f.channels() == 4) cv::cvtColor(f, f, cv::COLOR_BGRA2BGR);
  return f;
}

cv::Mat backToDepth(const cv::Mat& f, int depth) {
  cv::Mat out;
  f.convertTo(out, depth, fullScale(depth));
  return out;
}

// Monomials x^i y^j, i + j <= degree, on coordinates scaled to [-1, 1].
int termCount(int degree) { return (degree + 1) * (degree + 2) / 2; }
void monomials(double x, double y, int degree, float* out) {
  int k = 0;
  for (int d = 0; d <= degree; ++d)
    for (int i = 0; i <= d; ++i) out[k++] = static_cast<float>(std::pow(x, d - i) * std::pow(y, i));
}

// Fits a smooth lighting surface to one channel. Only paper counts: the table around the
// sheet, ink, printed markers and specks are outliers, dropped so they do not bend it.
// Returns the surface at out_size and the mean of the fit over the paper pixels.
std::pair<cv::Mat, double> fitSurface(const cv::Mat& channel, int degree, cv::Size out_size) {
  const int T = termCount(degree);
  const int N = channel.rows * channel.cols;
  cv::Mat A(N, T, CV_32F), b(N, 1, CV_32F);
  for (int y = 0, n = 0; y < channel.rows; ++y)
    for (int x = 0; x < channel.cols; ++x, ++n) {
      monomials(2.0 * (x + 0.5) / channel.cols - 1, 2.0 * (y + 0.5) / channel.rows - 1, degree, A.ptr<float>(n));
      b.at<float>(n) = channel.at<float>(y, x);
    }
  // Start from the bright pixels: paper is the brightest large thing in a blank-sheet photo.
  std::vector<float> sorted(b.begin<float>(), b.end<float>());
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() * 95 / 100), sorted.end());
  const float paper = sorted[sorted.size() * 95 / 100];
  if (paper < 0.02f) throw std::runtime_error("flat field: the blank sheet photo is black (lens cap on?)");
  std::vector<char> inlier(static_cast<std::size_t>(N));
  for (int n = 0; n < N; ++n) inlier[static_cast<std::size_t>(n)] = b.at<float>(n) > 0.35f * paper;
  cv::Mat coef;
  for (int iter = 0; iter < 5; ++iter) {
    cv::Mat Ai, bi;
    for (int n = 0; n < N; ++n)
      if (inlier[static_cast<std::size_t>(n)]) {
        Ai.push_back(A.row(n));
        bi.push_back(b.row(n));
      }
    if (Ai.rows < T * 4) throw std::runtime_error("flat field: too little blank paper in the photo to model the light");
    cv::solve(Ai, bi, coef, cv::DECOMP_QR);
    if (iter == 4) break;
    const cv::Mat fit = A * coef;
    for (int n = 0; n < N; ++n) {
      const float f = fit.at<float>(n), v = b.at<float>(n);
      const float r = f > 1e-6f ? (v - f) / f : -1.f;
      inlier[static_cast<std::size_t>(n)] = r > -0.04f && r < 0.08f;
    }
  }
  double paper_sum = 0;
  int paper_n = 0;
  const cv::Mat fit = A * coef;
  for (int n = 0; n < N; ++n)
    if (inlier[static_cast<std::size_t>(n)]) {
      paper_sum += fit.at<float>(n);
      ++paper_n;
    }
  cv::Mat out(out_size, CV_32F);
  std::vector<float> m(static_cast<std::size_t>(T));
  for (int y = 0; y < out_size.height; ++y)
    for (int x = 0; x < out_size.width; ++x) {
      monomials(2.0 * (x + 0.5) / out_size.width - 1, 2.0 * (y + 0.5) / out_size.height - 1, degree, m.data());
      double v = 0;
      for (int k = 0; k < T; ++k) v += m[static_cast<std::size_t>(k)] * coef.at<float>(k);
      out.at<float>(y, x) = static_cast<float>(v);
    }
  return {out, paper_sum / std::max(paper_n, 1)};
}

cv::Size fitWithin(cv::Size s, int side) {
  const double k = static_cast<double>(side) / std::max(s.width, s.height);
  return {std::max(1, static_cast<int>(std::lround(s.width * k))), std::max(1, static_cast<int>(std::lround(s.height * k)))};
}

}  // namespace

std::array<double, 3> whiteGains(const cv::Mat& photo, const cv::Rect& roi_in, double target) {
  const cv::Mat f = toFloat3(photo);
  cv::Rect roi = roi_in.area() > 0 ? roi_in : cv::Rect(f.cols / 4, f.rows / 4, f.cols / 2, f.rows / 2);
  roi &= cv::Rect(0, 0, f.cols, f.rows);
  if (roi.area() == 0) throw std::invalid_argument("white reference: region lies outside the photo");
  // Median per channel: a speck or a fibre on the card must not move the white point.
  std::vector<cv::Mat> ch;
  cv::split(f(roi), ch);
  std::array<double, 3> bgr{};
  for (int c = 0; c < 3; ++c) {
    std::vector<float> v(ch[static_cast<std::size_t>(c)].begin<float>(), ch[static_cast<std::size_t>(c)].end<float>());
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    bgr[static_cast<std::size_t>(c)] = v[v.size() / 2];
    if (bgr[static_cast<std::size_t>(c)] < 0.02)
      throw std::invalid_argument("white reference: the patch is black in one channel (wrong region, or lens cap on?)");
  }
  return {target / bgr[2], target / bgr[1], target / bgr[0]};
}

cv::Mat flatFieldGain(const cv::Mat& blank, const CalibrationParams& p) {
  if (p.flat_degree < 1 || p.flat_degree > 6) throw std::invalid_argument("flat field: degree must be 1..6");
  const cv::Mat f = toFloat3(blank);
  cv::Mat small;
  cv::resize(f, small, fitWithin(f.size(), 96), 0, 0, cv::INTER_AREA);
  std::vector<cv::Mat> ch;
  cv::split(small, ch);
  const cv::Size out = fitWithin(f.size(), p.flat_stored_side);
  std::vector<cv::Mat> gain(3);
  for (int c = 0; c < 3; ++c) {
    auto [light, paper_mean] = fitSurface(ch[static_cast<std::size_t>(c)], p.flat_degree, out);
    // Off the sheet the surface is extrapolated; bound it so the gain stays storable (< 2).
    cv::max(light, paper_mean / 1.99, light);
    cv::divide(paper_mean, light, gain[static_cast<std::size_t>(c)]);
  }
  cv::Mat g;
  cv::merge(gain, g);
  return g;
}

cv::Mat applyFlatField(const cv::Mat& photo, const cv::Mat& gain) {
  cv::Mat f = toFloat3(photo), g;
  cv::resize(gain, g, f.size(), 0, 0, cv::INTER_LINEAR);
  cv::multiply(f, g, f);
  return backToDepth(f, photo.depth());
}

cv::Mat applyWhite(const cv::Mat& photo, const std::array<double, 3>& rgb) {
  cv::Mat f = toFloat3(photo);
  cv::multiply(f, cv::Scalar(rgb[2], rgb[1], rgb[0]), f);
  return backToDepth(f, photo.depth());
}

db::Calibration computeCalibration(const CalibrationInputs& in) {
  const CalibrationParams& p = in.params;
  nlohmann::json params = {{"version", p.version}, {"white_target", p.white_target}, {"flat_model", "polynomial"},
                           {"flat_degree", p.flat_degree}};
  db::Calibration c;
  c.name = in.name;
  cv::Mat gain;
  if (!in.flat.empty()) {
    gain = flatFieldGain(in.flat, p);
    cv::Mat stored;
    gain.convertTo(stored, CV_16U, 32768.0);  // db's convention: gain * 32768
    c.flat_field = stored;
    params["flat_source_size"] = {in.flat.cols, in.flat.rows};
  }
  // The white reference is read after flat-fielding, so light falloff is not mistaken for a cast.
  const cv::Mat& white_src = !in.white.empty() ? in.white : in.flat;
  if (!white_src.empty()) {
    const cv::Mat w = gain.empty() ? white_src : applyFlatField(white_src, gain);
    const auto g = whiteGains(w, in.white_roi, p.white_target);
    c.white_rgb = {g[0], g[1], g[2]};
    params["white_source"] = in.white.empty() ? "flat" : "white";
  }
  if (!in.markers.empty()) {
    std::optional<SheetDetection> d = detectMarkerSheet(in.markers, in.layout, p.px_per_mm);
    params["rectified_by"] = "markers";
    if (!d) {
      if (auto corners = findSheetCorners(in.markers)) {
        d = sheetFromCorners(*corners, in.layout, p.px_per_mm);
        params["rectified_by"] = "sheet corners";
      }
    }
    if (!d) throw std::runtime_error("markers photo: found neither three of the four sheet markers nor the sheet's outline");
    std::array<double, 9> h{};
    for (int i = 0; i < 9; ++i) h[static_cast<std::size_t>(i)] = d->homography.val[i];
    c.homography = h;
    c.rectified_size = d->rectified_size;
    c.px_per_mm = d->px_per_mm;
    params["photo_px_per_mm"] = d->photo_px_per_mm;
    params["marker_rms_px"] = d->reprojection_rms_px;
    params["markers_found"] = d->marker_ids;
    params["sheet"] = {{"version", in.layout.version}, {"width_mm", in.layout.width_mm},
                       {"height_mm", in.layout.height_mm}, {"marker_mm", in.layout.marker_mm}};
  }
  c.params_json = params.dump();
  return c;
}

cv::Mat applyCalibration(const cv::Mat& photo, const db::Calibration& c, const ApplyOptions& o) {
  cv::Mat img = photo;
  if (o.flat && !c.flat_field.empty()) {
    cv::Mat gain;
    c.flat_field.convertTo(gain, CV_32F, 1.0 / 32768.0);
    if (gain.channels() == 1) cv::cvtColor(gain, gain, cv::COLOR_GRAY2BGR);
    img = applyFlatField(img, gain);
  }
  if (o.white) img = applyWhite(img, c.white_rgb);
  if (o.rectify && c.homography) {
    cv::Matx33d H;
    for (int i = 0; i < 9; ++i) H.val[i] = (*c.homography)[static_cast<std::size_t>(i)];
    img = rectify(img, H, c.rectified_size);
  }
  return img;
}

cv::Mat calibratedCapture(const db::Library& lib, std::int64_t capture_id, const ApplyOptions& o) {
  const cv::Mat photo = decodeCapture(lib, capture_id);
  const db::Capture cap = lib.capture(capture_id, false);
  if (!cap.calibration_id) return photo;
  return applyCalibration(photo, lib.calibration(*cap.calibration_id), o);
}

}  // namespace realbrush::capture
