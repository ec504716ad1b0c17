#include "realbrush/samples/ground_truth.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace realbrush::samples {
namespace {

using nlohmann::json;

/// Hundredths of a pixel are plenty and keep the files small.
double rounded(float v) { return std::round(static_cast<double>(v) * 100.0) / 100.0; }

json pointsToJson(const std::vector<cv::Point2f>& pts) {
  json a = json::array();
  for (const auto& p : pts) a.push_back({rounded(p.x), rounded(p.y)});
  return a;
}

json valuesToJson(const std::vector<float>& v) {
  json a = json::array();
  for (float x : v) a.push_back(rounded(x));
  return a;
}

std::vector<cv::Point2f> pointsFromJson(const json& a, const std::string& what) {
  if (!a.is_array()) throw Error(what + ": expected an array of [x, y]");
  std::vector<cv::Point2f> pts;
  pts.reserve(a.size());
  for (const auto& p : a) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
      throw Error(what + ": point is not [x, y]");
    pts.emplace_back(p[0].get<float>(), p[1].get<float>());
  }
  return pts;
}

json strokeToJson(const SampleStroke& s) {
  return {{"spine", pointsToJson(s.spine)}, {"width", valuesToJson(s.width)}, {"mask", s.mask_file}};
}

SampleStroke strokeFromJson(const json& j, const std::string& what) {
  SampleStroke s;
  s.spine = pointsFromJson(j.at("spine"), what + ".spine");
  s.width = j.at("width").get<std::vector<float>>();
  s.mask_file = j.at("mask").get<std::string>();
  if (s.width.size() != s.spine.size())
    throw Error(what + ": width has " + std::to_string(s.width.size()) + " values for " +
                std::to_string(s.spine.size()) + " spine points");
  return s;
}

json exemplarToJson(const SampleExemplar& e) {
  return {{"name", e.name},
          {"medium", e.medium},
          {"role", e.role},
          {"photo", e.photo_file},
          {"before_photo", e.before_photo_file},
          {"before_shift", {e.before_shift.x, e.before_shift.y}},
          {"region", {e.region.x, e.region.y, e.region.width, e.region.height}},
          {"crossing_angle_deg", e.crossing_angle_deg},
          {"rough_spine", pointsToJson(e.rough_spine)},
          {"rough_background_spine", pointsToJson(e.rough_background_spine)},
          {"foreground", strokeToJson(e.foreground)},
          {"background", strokeToJson(e.background)},
          {"smear_operator", e.smear_operator_file},
          {"smudge_operator", e.smudge_operator_file}};
}

SampleExemplar exemplarFromJson(const json& j, const std::string& file) {
  SampleExemplar e;
  e.name = j.at("name").get<std::string>();
  const std::string what = file + ": exemplar '" + e.name + "'";
  try {
    e.medium = j.at("medium").get<std::string>();
    e.role = j.at("role").get<std::string>();
    if (e.role != "shape" && e.role != "smear" && e.role != "smudge")
      throw Error(what + ": unknown role '" + e.role + "'");
    e.photo_file = j.at("photo").get<std::string>();
    e.before_photo_file = j.at("before_photo").get<std::string>();
    const auto shift = j.at("before_shift").get<std::vector<float>>();
    if (shift.size() != 2) throw Error(what + ": before_shift is not [dx, dy]");
    e.before_shift = {shift[0], shift[1]};
    const auto r = j.at("region").get<std::vector<int>>();
    if (r.size() != 4 || r[2] <= 0 || r[3] <= 0 || r[0] < 0 || r[1] < 0)
      throw Error(what + ": region is not [x, y, w, h] with positive size");
    e.region = {r[0], r[1], r[2], r[3]};
    e.crossing_angle_deg = j.at("crossing_angle_deg").get<double>();
    e.rough_spine = pointsFromJson(j.at("rough_spine"), what + ": rough_spine");
    e.rough_background_spine =
        pointsFromJson(j.at("rough_background_spine"), what + ": rough_background_spine");
    e.foreground = strokeFromJson(j.at("foreground"), what + ": foreground");
    e.background = strokeFromJson(j.at("background"), what + ": background");
    e.smear_operator_file = j.at("smear_operator").get<std::string>();
    e.smudge_operator_file = j.at("smudge_operator").get<std::string>();
  } catch (const json::exception& ex) {
    throw Error(what + ": " + ex.what());
  }
  return e;
}

SampleManifest manifestFromJson(const json& j, const std::string& file,
                                const std::filesystem::path& dir) {
  SampleManifest m;
  m.dir = dir;
  try {
    const int version = j.at("format_version").get<int>();
    if (version != kFormatVersion)
      throw Error(file + ": format_version " + std::to_string(version) + ", this build reads " +
                  std::to_string(kFormatVersion));
    m.seed = j.at("seed").get<std::uint64_t>();
    m.media = j.at("media").get<std::vector<std::string>>();
    for (const auto& p : j.at("photos")) {
      SamplePhoto ph;
      ph.file = p.at("file").get<std::string>();
      ph.medium = p.at("medium").get<std::string>();
      ph.kind = p.at("kind").get<std::string>();
      ph.width = p.at("width").get<int>();
      ph.height = p.at("height").get<int>();
      m.photos.push_back(std::move(ph));
    }
    for (const auto& e : j.at("exemplars")) m.exemplars.push_back(exemplarFromJson(e, file));
  } catch (const json::exception& ex) {
    throw Error(file + ": " + ex.what());
  }
  return m;
}

json manifestToJson(const SampleManifest& m) {
  json photos = json::array();
  for (const auto& p : m.photos)
    photos.push_back({{"file", p.file}, {"medium", p.medium}, {"kind", p.kind},
                      {"width", p.width}, {"height", p.height}});
  json exemplars = json::array();
  for (const auto& e : m.exemplars) exemplars.push_back(exemplarToJson(e));
  return {{"format_version", kFormatVersion}, {"seed", m.seed}, {"media", m.media},
          {"photos", photos}, {"exemplars", exemplars}};
}

SampleManifest readJsonFile(const std::filesystem::path& file, const std::filesystem::path& dir) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot open (run `rb-samples make` first?)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& ex) {
    throw Error(file.string() + ": not valid JSON: " + ex.what());
  }
  return manifestFromJson(j, file.string(), dir);
}

cv::Mat readRegionImage(const SampleManifest& m, const SampleExemplar& e, const std::string& file) {
  if (file.empty()) throw Error("exemplar '" + e.name + "': has no such ground-truth image");
  const auto path = m.dir / file;
  cv::Mat img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (img.empty()) throw Error(path.string() + ": missing or not an image (exemplar '" + e.name + "')");
  if (img.size() != e.region.size() || img.channels() != 1)
    throw Error(path.string() + ": expected a 1-channel " + std::to_string(e.region.width) + "x" +
                std::to_string(e.region.height) + " image (exemplar '" + e.name + "' region)");
  return img;
}

}  // namespace

SampleManifest readManifest(const std::filesystem::path& dir) {
  return readJsonFile(dir / "manifest.json", dir);
}

SampleManifest readSidecar(const std::filesystem::path& sidecar,
                           const std::filesystem::path& samples_dir) {
  return readJsonFile(sidecar, samples_dir);
}

void writeManifest(const SampleManifest& m, const std::filesystem::path& file) {
  const auto tmp = std::filesystem::path(file.string() + ".tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(tmp.string() + ": cannot write");
    out << manifestToJson(m).dump() << '\n';
    if (!out) throw Error(tmp.string() + ": write failed");
  }
  std::filesystem::rename(tmp, file);
}

cv::Mat readMask(const SampleManifest& m, const SampleExemplar& e, const std::string& file) {
  cv::Mat img = readRegionImage(m, e, file);
  if (img.depth() != CV_8U) throw Error((m.dir / file).string() + ": mask is not 8-bit");
  return img;
}

cv::Mat readOperator(const SampleManifest& m, const SampleExemplar& e, const std::string& file) {
  cv::Mat img = readRegionImage(m, e, file);
  if (img.depth() != CV_16U) throw Error((m.dir / file).string() + ": operator is not 16-bit");
  cv::Mat f;
  img.convertTo(f, CV_32F, 1.0 / 65535.0);
  return f;
}

}  // namespace realbrush::samples
