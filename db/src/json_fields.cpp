#include "json_fields.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "realbrush/db/library.hpp"

namespace realbrush::db::detail {

using nlohmann::json;

namespace {
// A polyline of a million points is ~30 MB of text; anything larger is not ours.
constexpr std::size_t kMaxJsonBytes = 64u << 20;

json parse(const std::string& text, const std::string& what) {
  if (text.size() > kMaxJsonBytes)
    throw Error(what + ": " + std::to_string(text.size()) + " bytes of JSON, over the " +
                std::to_string(kMaxJsonBytes) + " byte limit");
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) throw Error(what + ": not valid JSON");
  return j;
}
double finite(const json& v, const std::string& what) {
  if (!v.is_number()) throw Error(what + ": expected a number");
  double d = v.get<double>();
  if (!std::isfinite(d)) throw Error(what + ": number is not finite");
  return d;
}
}  // namespace

std::string polylineToJson(const std::vector<cv::Point2f>& pts) {
  json a = json::array();
  for (const auto& p : pts) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw Error("polyline point is not finite");
    a.push_back({p.x, p.y});
  }
  return a.dump();
}

std::vector<cv::Point2f> polylineFromJson(const std::string& text, const std::string& what) {
  json j = parse(text, what);
  if (!j.is_array()) throw Error(what + ": expected an array of [x, y] points");
  if (j.size() > kMaxPolylinePoints)
    throw Error(what + ": " + std::to_string(j.size()) + " points, over the limit of " +
                std::to_string(kMaxPolylinePoints));
  std::vector<cv::Point2f> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    const json& p = j[i];
    std::string at = what + ": point " + std::to_string(i);
    if (!p.is_array() || p.size() != 2) throw Error(at + ": expected [x, y]");
    out.emplace_back(static_cast<float>(finite(p[0], at)), static_cast<float>(finite(p[1], at)));
  }
  return out;
}

std::string matrix9ToJson(const std::array<double, 9>& m) {
  json a = json::array();
  for (double v : m) {
    if (!std::isfinite(v)) throw Error("matrix entry is not finite");
    a.push_back(v);
  }
  return a.dump();
}

std::array<double, 9> matrix9FromJson(const std::string& text, const std::string& what) {
  json j = parse(text, what);
  if (!j.is_array() || j.size() != 9) throw Error(what + ": expected an array of 9 numbers");
  std::array<double, 9> m{};
  for (std::size_t i = 0; i < 9; ++i) m[i] = finite(j[i], what);
  return m;
}

void checkJsonObject(const std::string& text, const std::string& what) {
  if (!parse(text, what).is_object()) throw Error(what + ": expected a JSON object");
}

}  // namespace realbrush::db::detail
