// Full-colour exemplars: the stroke's chroma relative to its dominant pigment, measured at
// extraction, resampled with the opacity in the index, laid on the user's colour in painting.
#include "chroma.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "index_data.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/synthesis.hpp"

namespace realbrush::runtime {

namespace {
float median(std::vector<float>& v) {
  if (v.empty()) return 0.f;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}
}  // namespace

ChromaOffsets measureChroma(const cv::Mat& lab, const cv::Mat& domain) {
  if (lab.type() != CV_32FC3 || domain.type() != CV_8UC1 || lab.size() != domain.size())
    throw std::invalid_argument("measureChroma: want CIELAB CV_32FC3 and a CV_8UC1 domain of one size");
  // The densest half of the stroke holds its dominant pigment; light tints and sparkles lie
  // in the other half more often than not.
  std::vector<float> Ls;
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x)
      if (domain.at<uchar>(y, x)) Ls.push_back(lab.at<cv::Vec3f>(y, x)[0]);
  if (Ls.size() < 4) throw std::invalid_argument("measureChroma: the domain is (nearly) empty");
  const float Lmid = median(Ls);
  std::vector<float> as, bs, pa, pb;
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x) {
      const cv::Vec3f& c = lab.at<cv::Vec3f>(y, x);
      if (domain.at<uchar>(y, x)) {
        if (c[0] <= Lmid) as.push_back(c[1]), bs.push_back(c[2]);
      } else {
        pa.push_back(c[1]), pb.push_back(c[2]);
      }
    }
  ChromaOffsets out;
  out.pigment = cv::Vec2f(median(as), median(bs));
  if (pa.size() >= 50) {
    // Robust spread (1.4826 MAD) of the paper's chroma: fibres and a stray speck do not count.
    const auto spread = [](std::vector<float>& v) {
      const float m = median(v);
      std::vector<float> d(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) d[i] = std::abs(v[i] - m);
      return 1.4826f * median(d);
    };
    out.noise = 0.5f * (spread(pa) + spread(pb));
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  out.offset.create(lab.size(), CV_32FC2);
  for (int y = 0; y < lab.rows; ++y)
    for (int x = 0; x < lab.cols; ++x) {
      const cv::Vec3f& c = lab.at<cv::Vec3f>(y, x);
      out.offset.at<cv::Vec2f>(y, x) = domain.at<uchar>(y, x)
                                           ? cv::Vec2f(c[1] - out.pigment[0], c[2] - out.pigment[1])
                                           : cv::Vec2f(nan, nan);
    }
  return out;
}

namespace derived {

cv::Mat encodeChroma(const cv::Mat& offset) {
  if (offset.type() != CV_32FC2) throw GeometryError("encodeChroma: want CV_32FC2");
  cv::Mat out(offset.size(), CV_16UC3);
  const auto u16 = [](float v) {
    return static_cast<std::uint16_t>(std::lround(std::clamp((v + 128.f) * 256.f, 0.f, 65535.f)));
  };
  for (int y = 0; y < offset.rows; ++y)
    for (int x = 0; x < offset.cols; ++x) {
      const cv::Vec2f d = offset.at<cv::Vec2f>(y, x);
      out.at<cv::Vec3w>(y, x) = std::isfinite(d[0]) && std::isfinite(d[1]) ? cv::Vec3w(u16(d[0]), u16(d[1]), 65535)
                                                                            : cv::Vec3w(0, 0, 0);
    }
  return out;
}

std::string chromaJson(const ChromaOffsets& c) {
  return nlohmann::json{{"version", 1}, {"pigment", {c.pigment[0], c.pigment[1]}}, {"noise", c.noise}}.dump();
}

ChromaOffsets decodeChroma(const cv::Mat& image, const std::string& json) {
  if (image.type() != CV_16UC3) throw GeometryError("chroma is not a 16-bit 3-channel image");
  ChromaOffsets c;
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    if (!j.is_object() || j.value("version", 0) != 1) throw GeometryError("chroma record is not version 1");
    const auto& p = j.at("pigment");
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() || !j.at("noise").is_number())
      throw GeometryError("chroma record needs pigment [a, b] and noise numbers");
    c.pigment = cv::Vec2f(p[0].get<float>(), p[1].get<float>());
    c.noise = j.at("noise").get<float>();
  } catch (const nlohmann::json::exception& e) {
    throw GeometryError(std::string("chroma record: ") + e.what());
  }
  if (!std::isfinite(c.pigment[0]) || !std::isfinite(c.pigment[1]) || std::abs(c.pigment[0]) > 200.f ||
      std::abs(c.pigment[1]) > 200.f)
    throw GeometryError("chroma record's pigment is outside +-200");
  if (!std::isfinite(c.noise) || c.noise < 0.f || c.noise > 50.f)
    throw GeometryError("chroma record's noise is outside 0..50");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  c.offset.create(image.size(), CV_32FC2);
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3w w = image.at<cv::Vec3w>(y, x);
      c.offset.at<cv::Vec2f>(y, x) =
          w[2] >= 32768 ? cv::Vec2f(w[0] / 256.f - 128.f, w[1] / 256.f - 128.f) : cv::Vec2f(nan, nan);
    }
  return c;
}

}  // namespace derived

namespace detail {

cv::Mat chromaGrid(const ChromaOffsets& c, const cv::Mat& mx, const cv::Mat& my, const cv::Mat& opacity) {
  // Observed chroma, paper (outside the domain) as zero: what the photo shows there.
  cv::Mat obs(c.offset.size(), CV_32FC2);
  for (int y = 0; y < obs.rows; ++y)
    for (int x = 0; x < obs.cols; ++x) {
      const cv::Vec2f d = c.offset.at<cv::Vec2f>(y, x);
      obs.at<cv::Vec2f>(y, x) = std::isnan(d[0]) ? cv::Vec2f(0, 0) : d + c.pigment;
    }
  cv::Mat G;
  cv::remap(obs, G, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0, 0));
  // The grid's pigment in its own units (chroma per unit opacity), over its densest texels.
  std::vector<float> pa, pb;
  for (const float lo : {0.6f, 0.3f}) {
    for (int r = 0; r < G.rows; ++r)
      for (int k = 0; k < G.cols; ++k) {
        const float o = opacity.at<float>(r, k);
        if (o < lo) continue;
        pa.push_back(G.at<cv::Vec2f>(r, k)[0] / o);
        pb.push_back(G.at<cv::Vec2f>(r, k)[1] / o);
      }
    if (pa.size() >= 16) break;
    pa.clear(), pb.clear();
  }
  const cv::Vec2f p(median(pa), median(pb));
  // Deviations within twice the noise are the camera's, not the paint's.
  const float core = 2.f * c.noise;
  cv::Mat Gc(G.size(), CV_32FC2);
  for (int r = 0; r < G.rows; ++r)
    for (int k = 0; k < G.cols; ++k) {
      const float o = opacity.at<float>(r, k);
      cv::Vec2f d = G.at<cv::Vec2f>(r, k) - o * p;
      const float n = std::hypot(d[0], d[1]);
      d = n > core && o > 0.f ? d * ((n - core) / n) : cv::Vec2f(0, 0);
      Gc.at<cv::Vec2f>(r, k) = o * p + d;
    }
  // Split each deviation d (premultiplied) by what it is. Along p's hue it is the pigment's
  // own saturation, varying with the paint's thickness and the light on its ridges: kept
  // relative to |p| so it scales with the colour painted. Across p's hue it is colour of its
  // own (a hue shift, gold flakes, a second load on the brush): kept as photographed. Where
  // the paint's hue turns from the pigment's by 15-30 degrees or more (and it has chroma, over
  // `far`) the whole deviation is colour of its own, so a flake keeps all of its difference
  // from the body; a grey pigment (|p| under ~8) has no hue, so all of it is kept as is.
  const float pn = std::hypot(p[0], p[1]);
  const cv::Vec2f ph = pn > 1e-3f ? p * (1.f / pn) : cv::Vec2f(1, 0);
  const float far = std::max(12.f, 6.f * c.noise);
  const auto smooth = [](float e0, float e1, float x) {
    const float t = std::clamp((x - e0) / (e1 - e0), 0.f, 1.f);
    return t * t * (3 - 2 * t);
  };
  const float hued = smooth(4.f, 10.f, pn);
  cv::Mat D(G.size(), CV_32FC3);
  for (int r = 0; r < G.rows; ++r)
    for (int k = 0; k < G.cols; ++k) {
      const float o = opacity.at<float>(r, k);
      const cv::Vec2f d = Gc.at<cv::Vec2f>(r, k) - o * p;
      // The paint's hue here against the pigment's, where it has chroma enough to have one.
      const cv::Vec2f X = p + d * (1.f / std::max(o, kChromaMinOpacity));
      const float xn = std::hypot(X[0], X[1]);
      const float turn = xn > 1e-3f ? std::acos(std::clamp(X.dot(ph) / xn, -1.f, 1.f)) : 0.f;
      const float own_hue = smooth(0.5f * far, far, xn) * smooth(0.26f, 0.52f, turn);  // 15..30 deg
      const float along = hued * (1.f - own_hue);
      const float radial = along * d.dot(ph);
      const cv::Vec2f own = d - radial * ph;
      D.at<cv::Vec3f>(r, k) = cv::Vec3f(pn > 1e-3f ? radial / pn : 0.f, own[0], own[1]);
    }
  return D;
}

cv::Vec3f sampleChroma(const IndexedExemplar& x, float ie, float v) {
  const cv::Mat& A = x.chroma;
  if (A.empty()) return {0, 0, 0};
  const float c = std::clamp(ie, 0.f, float(x.summary.samples - 1)) * x.texels_per_sample;
  const float r = std::clamp((v / kVMargin + 1.f) * 0.5f, 0.f, 1.f) * (A.rows - 1);
  const int c0 = std::min(static_cast<int>(c), A.cols - 2), r0 = std::min(static_cast<int>(r), A.rows - 2);
  const float fc = c - c0, fr = r - r0;
  const cv::Vec3f* p0 = A.ptr<cv::Vec3f>(r0);
  const cv::Vec3f* p1 = A.ptr<cv::Vec3f>(r0 + 1);
  return (p0[c0] * (1 - fc) + p0[c0 + 1] * fc) * (1 - fr) + (p1[c0] * (1 - fc) + p1[c0 + 1] * fc) * fr;
}

}  // namespace detail

cv::Mat inkImage(const SynthesizedStroke& s) {
  cv::Mat out(s.alpha.size(), CV_32FC3, cv::Scalar(s.ink[0], s.ink[1], s.ink[2]));
  if (s.chroma.empty() || s.chroma.size() != s.alpha.size() || s.chroma.type() != CV_32FC3) return out;
  const cv::Vec2f t(s.ink[1], s.ink[2]);
  for (int y = 0; y < out.rows; ++y) {
    const float* a = s.alpha.ptr<float>(y);
    const cv::Vec3f* d = s.chroma.ptr<cv::Vec3f>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < out.cols; ++x) {
      const float inv = 1.f / std::max(a[x], detail::kChromaMinOpacity);
      // The pigment's saturation follows the user's colour (never below none of it); the
      // colour across its hue is laid as it was photographed.
      const cv::Vec2f c = t * std::max(0.f, 1.f + d[x][0] * inv) + cv::Vec2f(d[x][1], d[x][2]) * inv;
      o[x] = Lab(s.ink[0], c[0], c[1]);
    }
  }
  return out;
}

}  // namespace realbrush::runtime
