// Encodings of derived exemplar records (exemplar_data.hpp).
#include "realbrush/runtime/exemplar_data.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

namespace realbrush::runtime::derived {

namespace {
inline uint16_t toU16(float x) {
  if (!std::isfinite(x)) return 0;
  return static_cast<uint16_t>(std::lround(std::clamp(x, 0.0f, 1.0f) * 65535.0f));
}
void requireType(const cv::Mat& m, int type, const char* what) {
  if (m.empty()) throw GeometryError(std::string(what) + ": image is empty");
  if (m.type() != type)
    throw GeometryError(std::string(what) + ": unexpected image type " + std::to_string(m.type()) +
                        " (want " + std::to_string(type) + ")");
}
}  // namespace

cv::Mat encodeUV(const cv::Mat& uv) {
  requireType(uv, CV_32FC2, "encodeUV");
  cv::Mat out(uv.size(), CV_16UC3);
  for (int y = 0; y < uv.rows; ++y) {
    const cv::Vec2f* s = uv.ptr<cv::Vec2f>(y);
    cv::Vec3w* d = out.ptr<cv::Vec3w>(y);
    for (int x = 0; x < uv.cols; ++x) {
      const bool valid = std::isfinite(s[x][0]) && std::isfinite(s[x][1]);
      d[x] = valid ? cv::Vec3w(toU16(s[x][0]), toU16((s[x][1] + 1.0f) * 0.5f), 65535) : cv::Vec3w(0, 0, 0);
    }
  }
  return out;
}

cv::Mat decodeUV(const cv::Mat& encoded) {
  requireType(encoded, CV_16UC3, "decodeUV");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::Mat out(encoded.size(), CV_32FC2);
  for (int y = 0; y < encoded.rows; ++y) {
    const cv::Vec3w* s = encoded.ptr<cv::Vec3w>(y);
    cv::Vec2f* d = out.ptr<cv::Vec2f>(y);
    for (int x = 0; x < encoded.cols; ++x)
      d[x] = s[x][2] >= 32768 ? cv::Vec2f(s[x][0] / 65535.0f, s[x][1] / 65535.0f * 2.0f - 1.0f) : cv::Vec2f(nan, nan);
  }
  return out;
}

cv::Mat encodeLightness(const cv::Mat& L) {
  requireType(L, CV_32FC1, "encodeLightness");
  cv::Mat out(L.size(), CV_16UC1);
  for (int y = 0; y < L.rows; ++y) {
    const float* s = L.ptr<float>(y);
    uint16_t* d = out.ptr<uint16_t>(y);
    for (int x = 0; x < L.cols; ++x) d[x] = toU16(s[x] / 100.0f);
  }
  return out;
}

cv::Mat decodeLightness(const cv::Mat& encoded) {
  requireType(encoded, CV_16UC1, "decodeLightness");
  cv::Mat out;
  encoded.convertTo(out, CV_32F, 100.0 / 65535.0);
  return out;
}

cv::Mat encodeUnit(const cv::Mat& x) {
  requireType(x, CV_32FC1, "encodeUnit");
  cv::Mat out(x.size(), CV_16UC1);
  for (int y = 0; y < x.rows; ++y) {
    const float* s = x.ptr<float>(y);
    uint16_t* d = out.ptr<uint16_t>(y);
    for (int c = 0; c < x.cols; ++c) d[c] = toU16(s[c]);
  }
  return out;
}

cv::Mat decodeUnit(const cv::Mat& encoded) {
  requireType(encoded, CV_16UC1, "decodeUnit");
  cv::Mat out;
  encoded.convertTo(out, CV_32F, 1.0 / 65535.0);
  return out;
}

namespace {
using nlohmann::json;

double number(const json& j, const std::string& what) {
  if (!j.is_number()) throw GeometryError(what + " is not a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw GeometryError(what + " is not finite");
  return v;
}

cv::Point2f point(const json& j, const std::string& what) {
  if (!j.is_array() || j.size() != 2) throw GeometryError(what + " is not an [x, y] pair");
  return {static_cast<float>(number(j[0], what + ".x")), static_cast<float>(number(j[1], what + ".y"))};
}

json pointJson(cv::Point2f p) { return json::array({p.x, p.y}); }

void requireVersion(const json& j, const std::string& what) {
  if (!j.is_object()) throw GeometryError(what + " JSON is not an object");
  if (!j.contains("version") || !j["version"].is_number_integer())
    throw GeometryError(what + " JSON has no integer \"version\"");
  if (j["version"].get<int>() != 1)
    throw GeometryError(what + " JSON version " + std::to_string(j["version"].get<int>()) + " is not supported (want 1)");
}
}  // namespace

nlohmann::json toJson(const Vectorization& v) {
  json samples = json::array();
  for (const auto& s : v.samples) samples.push_back({s.x.x, s.x.y, s.l.x, s.l.y, s.r.x, s.r.y});
  return json{{"version", 1}, {"samples", samples}, {"u", v.u}};
}

Vectorization vectorizationFromJson(const nlohmann::json& j) {
  requireVersion(j, "vectorization");
  if (!j.contains("samples") || !j["samples"].is_array()) throw GeometryError("vectorization JSON has no \"samples\" array");
  if (!j.contains("u") || !j["u"].is_array()) throw GeometryError("vectorization JSON has no \"u\" array");
  const auto& js = j["samples"];
  const auto& ju = j["u"];
  if (js.size() < 2 || js.size() > 10000)
    throw GeometryError("vectorization has " + std::to_string(js.size()) + " samples (want 2..10000)");
  if (ju.size() != js.size())
    throw GeometryError("vectorization has " + std::to_string(js.size()) + " samples but " + std::to_string(ju.size()) + " u values");
  Vectorization v;
  v.samples.reserve(js.size());
  v.u.reserve(js.size());
  for (size_t i = 0; i < js.size(); ++i) {
    const std::string what = "vectorization sample " + std::to_string(i);
    const auto& s = js[i];
    if (!s.is_array() || s.size() != 6) throw GeometryError(what + " is not [xx, xy, lx, ly, rx, ry]");
    float c[6];
    for (int k = 0; k < 6; ++k) c[k] = static_cast<float>(number(s[k], what));
    v.samples.push_back({{c[0], c[1]}, {c[2], c[3]}, {c[4], c[5]}});
    const double u = number(ju[i], "vectorization u " + std::to_string(i));
    if (u < 0 || u > 1) throw GeometryError("vectorization u " + std::to_string(i) + " is outside 0..1");
    if (i > 0 && u < v.u.back()) throw GeometryError("vectorization u is not monotone at sample " + std::to_string(i));
    v.u.push_back(static_cast<float>(u));
  }
  return v;
}

nlohmann::json toJson(const InteractionGeometry& g) {
  json p = json::array();
  for (int i = 1; i <= 7; ++i) p.push_back(pointJson(g.p[i]));
  json lines = json::array();
  for (const auto& pl : g.polylines) {
    json l = json::array();
    for (const auto& q : pl) l.push_back(pointJson(q));
    lines.push_back(l);
  }
  return json{{"version", 1}, {"p", p}, {"polylines", lines},
              {"overlap_length", g.overlap_length}, {"trailing_length", g.trailing_length}};
}

InteractionGeometry interactionFromJson(const nlohmann::json& j) {
  requireVersion(j, "interaction");
  InteractionGeometry g;
  if (!j.contains("p") || !j["p"].is_array() || j["p"].size() != 7)
    throw GeometryError("interaction JSON needs \"p\": 7 key points p1..p7");
  for (int i = 1; i <= 7; ++i) g.p[i] = point(j["p"][i - 1], "interaction key point p" + std::to_string(i));
  if (!j.contains("polylines") || !j["polylines"].is_array() || j["polylines"].size() != 8)
    throw GeometryError("interaction JSON needs \"polylines\": 8 polylines");
  for (size_t k = 0; k < 8; ++k) {
    const auto& l = j["polylines"][k];
    const std::string what = "interaction polyline " + std::to_string(k);
    if (!l.is_array() || l.size() > 100000) throw GeometryError(what + " is not an array of points");
    Polyline pl;
    for (size_t i = 0; i < l.size(); ++i) pl.push_back(point(l[i], what + " point " + std::to_string(i)));
    g.polylines.push_back(std::move(pl));
  }
  for (size_t k = 0; k < 6; ++k)
    if (g.polylines[k].size() < 2)
      throw GeometryError("interaction polyline " + std::to_string(k) + " (an edge of the overlap) has fewer than 2 points");
  g.overlap_length = j.contains("overlap_length") ? number(j["overlap_length"], "interaction overlap_length") : 0.0;
  g.trailing_length = j.contains("trailing_length") ? number(j["trailing_length"], "interaction trailing_length") : 0.0;
  if (g.overlap_length < 0 || g.trailing_length < 0) throw GeometryError("interaction lengths must not be negative");
  return g;
}

}  // namespace realbrush::runtime::derived
