// Fuzz targets for what a user or another program hands the runtime's parsers: stroke
// scripts (JSON), SVG path data, and the derived JSON records a library holds.
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz_target.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/script.hpp"

namespace rt = realbrush::runtime;

// A stroke script: any JSON the parser accepts, then parseScript's checks (ScriptError only).
RB_FUZZ_TARGET(script_json) {
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, false);
  if (j.is_discarded()) return 0;
  try {
    (void)rt::parseScript(j, {});
  } catch (const rt::ScriptError&) {
  }
  return 0;
}

// SVG path data within a 2000 px canvas's box (as parseScript sets it up).
RB_FUZZ_TARGET(svg_path) {
  const std::string d(reinterpret_cast<const char*>(data), size);
  rt::SvgLimits limits;
  limits.min_x = limits.min_y = -2000;
  limits.max_x = limits.max_y = 4000;
  limits.max_points = 200000;
  try {
    (void)rt::parseSvgPath(d, 2.0, limits);
  } catch (const rt::ScriptError&) {
  }
  return 0;
}

// The derived JSON records the runtime parses from a library (vectorization, interaction
// geometry): first byte picks the parser, the rest is the JSON text.
RB_FUZZ_TARGET(derived_json) {
  if (size < 1) return 0;
  const nlohmann::json j = nlohmann::json::parse(data + 1, data + size, nullptr, false);
  if (j.is_discarded()) return 0;
  try {
    if (data[0] % 2 == 0)
      (void)rt::derived::vectorizationFromJson(j);
    else
      (void)rt::derived::interactionFromJson(j);
  } catch (const rt::GeometryError&) {
  }
  return 0;
}

