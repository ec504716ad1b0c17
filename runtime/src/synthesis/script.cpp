#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/script.hpp"

namespace realbrush::runtime {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw ScriptError(where + ": " + what);
}

float finiteNumber(const json& v, const std::string& where, const std::string& name) {
  if (!v.is_number()) fail(where, name + " must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(where, name + " is not finite");
  return static_cast<float>(d);
}

/// Where a script's points may lie: the canvas and a margin of its larger side each way.
struct Area {
  double min_x, min_y, max_x, max_y;
  std::string text() const {
    char buf[200];
    std::snprintf(buf, sizeof buf, "x %g..%g, y %g..%g (the canvas and a margin of its larger side)", min_x, max_x,
                  min_y, max_y);
    return buf;
  }
};

Area areaOf(int width, int height) {
  const double m = std::max(width, height);
  return {-m, -m, width + m, height + m};
}

ScriptStroke parseStroke(const json& s, int index, Polyline* svg_points, const Area& area, int layer_count) {
  const std::string where = "stroke " + std::to_string(index);
  if (!s.is_object()) fail(where, "must be an object");
  ScriptStroke st;
  st.index = index;
  st.seed = static_cast<std::uint64_t>(index);
  if (s.contains("tool") && s["tool"].is_string() && s["tool"].get<std::string>() == "dry") {
    // Not a stroke: the paint so far dries (waiting, a hair dryer, fixative on charcoal).
    for (const char* k : {"medium", "points", "svg"})
      if (s.contains(k)) fail(where, std::string("a \"dry\" entry takes no \"") + k + "\" (it paints nothing)");
    if (s.contains("layer")) fail(where, "a \"dry\" entry takes no \"layer\" (all the paint dries)");
    st.tool = "dry";
    return st;
  }
  if (!s.contains("medium") || !s["medium"].is_string() || s["medium"].get<std::string>().empty())
    fail(where, "needs \"medium\" (the name of a medium in the library)");
  st.medium = s["medium"].get<std::string>();
  if (s.contains("color")) {
    if (!s["color"].is_string()) fail(where, "\"color\" must be a string like \"#aa3322\"");
    try {
      st.color = parseHexColor(s["color"].get<std::string>());
    } catch (const std::invalid_argument& e) {
      fail(where, e.what());
    }
  }
  if (s.contains("tool")) {
    if (!s["tool"].is_string()) fail(where, "\"tool\" must be a string");
    st.tool = s["tool"].get<std::string>();
    if (st.tool != "paint" && st.tool != "smudge")
      fail(where, "tool \"" + st.tool + "\" is not supported (\"paint\", \"smudge\" or \"dry\")");
  }
  if (s.contains("smear")) {
    if (!s["smear"].is_boolean()) fail(where, "\"smear\" must be true or false");
    st.smear = s["smear"].get<bool>();
  }
  if (s.contains("colour_model")) {
    if (!s["colour_model"].is_string()) fail(where, "\"colour_model\" must be a string");
    st.colour_model = s["colour_model"].get<std::string>();
    if (st.colour_model != "L" && st.colour_model != "user" && st.colour_model != "full" && st.colour_model != "paper")
      fail(where, "colour_model \"" + st.colour_model + "\" is not supported (\"L\", \"full\" or \"paper\")");
  }
  if (s.contains("layer")) {
    if (!s["layer"].is_number_integer()) fail(where, "\"layer\" must be an integer (an index into canvas.layers)");
    const long long l = s["layer"].get<long long>();
    if (l < 0 || l >= layer_count)
      fail(where, "\"layer\" " + std::to_string(l) + " is not one of the canvas's layers (0.." +
                      std::to_string(layer_count - 1) + ")");
    st.layer = static_cast<int>(l);
  }
  if (s.contains("quality")) {
    if (!s["quality"].is_string()) fail(where, "\"quality\" must be a string");
    st.quality = s["quality"].get<std::string>();
    if (st.quality != "quick" && st.quality != "high")
      fail(where, "quality \"" + st.quality + "\" is not supported (\"quick\" or \"high\")");
  }
  if (s.contains("seed")) {
    if (!s["seed"].is_number_unsigned())
      fail(where, "\"seed\" must be a non-negative integer");
    st.seed = s["seed"].get<std::uint64_t>();
  }
  if (s.contains("width")) {
    const float w = finiteNumber(s["width"], where, "\"width\"");
    if (w <= 0.5f || w > 1000.f) fail(where, "\"width\" must be in (0.5, 1000] px");
    st.width = w;
  }
  if (s.contains("brush_size")) {
    st.brush_size = finiteNumber(s["brush_size"], where, "\"brush_size\"");
    if (st.brush_size <= 0.05f || st.brush_size > 50.f) fail(where, "\"brush_size\" must be in (0.05, 50]");
  }
  if (st.width && *st.width * st.brush_size > 2000.f)
    fail(where, "\"width\" x \"brush_size\" is over 2000 px");
  const bool has_points = s.contains("points"), has_svg = s.contains("svg");
  if (has_points == has_svg) fail(where, "needs exactly one of \"points\" or \"svg\"");
  if (has_points) {
    const json& pts = s["points"];
    if (!pts.is_array()) fail(where, "\"points\" must be an array of [x, y] or [x, y, pressure]");
    if (pts.size() > static_cast<std::size_t>(Script::kMaxPointsPerStroke))
      fail(where, "more than " + std::to_string(Script::kMaxPointsPerStroke) + " points");
    bool with_pressure = false;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const std::string pw = where + ", point " + std::to_string(i);
      const json& p = pts[i];
      if (!p.is_array() || p.size() < 2 || p.size() > 3) fail(pw, "must be [x, y] or [x, y, pressure]");
      if (i == 0) with_pressure = p.size() == 3;
      if ((p.size() == 3) != with_pressure) fail(pw, "pressure given on some points but not all");
      const float x = finiteNumber(p[0], pw, "x"), y = finiteNumber(p[1], pw, "y");
      if (x < area.min_x || x > area.max_x || y < area.min_y || y > area.max_y) {
        char buf[80];
        std::snprintf(buf, sizeof buf, "(%g, %g)", x, y);
        fail(pw, std::string(buf) + " lies outside " + area.text());
      }
      st.points.emplace_back(x, y);
      if (with_pressure) {
        const float pr = finiteNumber(p[2], pw, "pressure");
        if (pr < 0.f || pr > 1.f) fail(pw, "pressure must be in 0..1");
        st.pressure.push_back(pr);
      }
    }
  } else {
    if (!s["svg"].is_string()) fail(where, "\"svg\" must be a string of SVG path data");
    std::vector<Polyline> paths;
    try {
      SvgLimits lim;
      lim.min_x = area.min_x;
      lim.min_y = area.min_y;
      lim.max_x = area.max_x;
      lim.max_y = area.max_y;
      lim.max_points = static_cast<std::size_t>(Script::kMaxPointsPerStroke);
      lim.area = "the canvas and a margin of its larger side";
      paths = parseSvgPath(s["svg"].get<std::string>(), 2.0, lim);
    } catch (const ScriptError& e) {
      fail(where, e.what());
    }
    if (paths.size() != 1)
      fail(where, "\"svg\" must hold exactly one subpath (it has " + std::to_string(paths.size()) +
                      "); use one stroke per subpath");
    st.points = paths[0];
    if (svg_points) *svg_points = paths[0];
  }
  if (st.points.empty()) fail(where, "is empty (no points)");
  double length = 0;
  for (std::size_t i = 1; i < st.points.size(); ++i) {
    length += std::hypot(double(st.points[i].x) - st.points[i - 1].x, double(st.points[i].y) - st.points[i - 1].y);
    if (length > Script::kMaxStrokeLength)
      fail(where, "path is longer than " + std::to_string(static_cast<long long>(Script::kMaxStrokeLength)) +
                      " px (the limit per stroke) by point " + std::to_string(i));
  }
  st.length = length;
  // One point, or points within a pixel, is a tap: synthesis paints a dab.
  return st;
}

}  // namespace

Script parseScript(const json& j, const std::filesystem::path& base_dir) {
  if (!j.is_object()) throw ScriptError("script: must be a JSON object with \"canvas\" and \"strokes\"");
  if (j.contains("version") && (!j["version"].is_number_integer() || j["version"].get<int>() != 1))
    throw ScriptError("script: \"version\" must be 1");
  if (!j.contains("canvas") || !j["canvas"].is_object()) throw ScriptError("script: needs a \"canvas\" object");
  const json& c = j["canvas"];
  Script script;
  for (const char* k : {"width", "height"}) {
    if (!c.contains(k) || !c[k].is_number_integer())
      throw ScriptError(std::string("canvas: \"") + k + "\" must be an integer");
    const long long v = c[k].get<long long>();
    if (v < 1 || v > TiledCanvas::kMaxSide)
      throw ScriptError(std::string("canvas: \"") + k + "\" = " + std::to_string(v) + " is outside 1.." +
                        std::to_string(TiledCanvas::kMaxSide));
    (std::string(k) == "width" ? script.width : script.height) = static_cast<int>(v);
  }
  if (c.contains("background")) {
    if (!c["background"].is_string()) throw ScriptError("canvas: \"background\" must be a string");
    const std::string bg = c["background"].get<std::string>();
    if (!bg.empty() && bg[0] == '#') {
      try {
        script.paper = parseHexColor(bg);
      } catch (const std::invalid_argument& e) {
        throw ScriptError(std::string("canvas: background: ") + e.what());
      }
    } else if (!bg.empty()) {
      std::filesystem::path p(bg);
      script.background_photo = p.is_absolute() ? p : base_dir / p;
    }
  }
  if (c.contains("layers")) {
    // Bottom first; [0] is the background (paper or photo), the rest transparent paint layers.
    const json& ls = c["layers"];
    if (!ls.is_array() || ls.empty() || ls.size() > static_cast<std::size_t>(Script::kMaxLayers))
      throw ScriptError("canvas: \"layers\" must be an array of 1.." + std::to_string(Script::kMaxLayers) +
                        " layers (the first is the background)");
    script.layers.clear();
    for (std::size_t i = 0; i < ls.size(); ++i) {
      const std::string where = "canvas: layer " + std::to_string(i);
      const json& l = ls[i];
      if (!l.is_object()) fail(where, "must be an object");
      ScriptLayer layer;
      layer.name = i == 0 ? "Background" : "Layer " + std::to_string(i);
      if (l.contains("name")) {
        if (!l["name"].is_string()) fail(where, "\"name\" must be a string");
        layer.name = l["name"].get<std::string>();
      }
      if (l.contains("opacity")) {
        layer.opacity = finiteNumber(l["opacity"], where, "\"opacity\"");
        if (layer.opacity < 0.f || layer.opacity > 1.f) fail(where, "\"opacity\" must be in 0..1");
      }
      if (l.contains("visible")) {
        if (!l["visible"].is_boolean()) fail(where, "\"visible\" must be true or false");
        layer.visible = l["visible"].get<bool>();
      }
      script.layers.push_back(std::move(layer));
    }
    script.layered = true;
  }
  if (!j.contains("strokes") || !j["strokes"].is_array()) throw ScriptError("script: needs a \"strokes\" array");
  const json& strokes = j["strokes"];
  if (strokes.size() > static_cast<std::size_t>(Script::kMaxStrokes))
    throw ScriptError("script: more than " + std::to_string(Script::kMaxStrokes) + " strokes");
  const Area area = areaOf(script.width, script.height);
  double total_length = 0;
  long long total_points = 0;
  for (std::size_t i = 0; i < strokes.size(); ++i) {
    script.strokes.push_back(parseStroke(strokes[i], static_cast<int>(i), nullptr, area, static_cast<int>(script.layers.size())));
    total_length += script.strokes.back().length;
    total_points += static_cast<long long>(script.strokes.back().points.size());
    if (total_length > Script::kMaxScriptLength)
      throw ScriptError("stroke " + std::to_string(i) + ": the strokes so far are " +
                        std::to_string(static_cast<long long>(total_length)) + " px long in all, over the " +
                        std::to_string(static_cast<long long>(Script::kMaxScriptLength)) + " px limit per script");
    if (total_points > Script::kMaxScriptPoints)
      throw ScriptError("stroke " + std::to_string(i) + ": the strokes so far have " + std::to_string(total_points) +
                        " points in all, over the " + std::to_string(Script::kMaxScriptPoints) + " limit per script");
  }
  return script;
}

Script loadScript(const std::filesystem::path& file) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(file, ec);
  if (!ec && bytes > (64u << 20))
    throw ScriptError(file.string() + ": " + std::to_string(bytes >> 20) + " MiB, over the 64 MiB limit for a script");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScriptError(file.string() + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  json j;
  try {
    j = json::parse(ss.str());
  } catch (const json::exception& e) {
    throw ScriptError(file.string() + ": malformed JSON: " + e.what());
  }
  try {
    return parseScript(j, file.parent_path());
  } catch (const ScriptError& e) {
    throw ScriptError(file.string() + ": " + e.what());
  }
}

}  // namespace realbrush::runtime
