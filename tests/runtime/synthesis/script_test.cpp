#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "realbrush/runtime/script.hpp"

using namespace realbrush::runtime;
using nlohmann::json;

namespace {

json validScript() {
  return json::parse(R"({
    "canvas": {"width": 400, "height": 300, "background": "#f4efe4"},
    "strokes": [
      {"medium": "oil", "color": "#aa3322", "tool": "paint", "seed": 9,
       "points": [[10, 10, 0.5], [100, 20, 0.8], [200, 40, 1.0]]},
      {"medium": "charcoal", "width": 12, "svg": "M 10 100 C 50 50 100 150 200 100"}
    ]})");
}

// The error names the stroke by index and contains `cause`.
void expectStrokeError(const json& j, int index, const std::string& cause) {
  try {
    parseScript(j);
    FAIL() << "accepted: " << j.dump();
  } catch (const ScriptError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("stroke " + std::to_string(index)), std::string::npos) << msg;
    EXPECT_NE(msg.find(cause), std::string::npos) << msg;
  }
}

json withStroke(const json& stroke) {
  json j = validScript();
  j["strokes"].push_back(stroke);
  return j;
}

}  // namespace

TEST(Script, ValidScriptParsesWithDefaults) {
  const Script s = parseScript(validScript());
  EXPECT_EQ(s.width, 400);
  EXPECT_EQ(s.height, 300);
  EXPECT_EQ(s.paper, Rgb8(0xf4, 0xef, 0xe4));
  EXPECT_TRUE(s.background_photo.empty());
  ASSERT_EQ(s.strokes.size(), 2u);
  EXPECT_EQ(s.strokes[0].medium, "oil");
  EXPECT_EQ(s.strokes[0].seed, 9u);
  EXPECT_EQ(s.strokes[0].color, Rgb8(0xaa, 0x33, 0x22));
  ASSERT_EQ(s.strokes[0].pressure.size(), 3u);
  EXPECT_FLOAT_EQ(s.strokes[0].pressure[1], 0.8f);
  EXPECT_FALSE(s.strokes[0].width.has_value());
  EXPECT_EQ(s.strokes[1].seed, 1u);  // default seed: the index
  EXPECT_EQ(s.strokes[1].color, Rgb8(0, 0, 0));
  EXPECT_FLOAT_EQ(*s.strokes[1].width, 12.f);
  EXPECT_GT(s.strokes[1].points.size(), 50u);
  EXPECT_EQ(s.strokes[1].points.back(), cv::Point2f(200, 100));
}

TEST(Script, BackgroundPhotoResolvesAgainstTheScriptFolder) {
  json j = validScript();
  j["canvas"]["background"] = "photos/paper.jpg";
  const Script s = parseScript(j, "/data/scripts");
  EXPECT_EQ(s.background_photo, std::filesystem::path("/data/scripts/photos/paper.jpg"));
}

TEST(Script, EveryBadStrokeIsNamedByIndexWithItsCause) {
  const json p2 = json::array({json::array({0, 0}), json::array({50, 0})});
  expectStrokeError(withStroke({{"points", p2}}), 2, "medium");
  expectStrokeError(withStroke({{"medium", "oil"}, {"points", json::array()}}), 2, "empty");
  expectStrokeError(withStroke({{"medium", "oil"}, {"points", json::array({json::array({5, 5}), json::array({"x", 5})})}}),
                    2, "point 1");
  expectStrokeError(withStroke({{"medium", "oil"}, {"points", json::array({json::array({5, 5, 0.5}), json::array({50, 5})})}}),
                    2, "pressure");
  expectStrokeError(withStroke({{"medium", "oil"}, {"points", json::array({json::array({5, 5, 1.5}), json::array({50, 5, 1})})}}),
                    2, "0..1");
  expectStrokeError(withStroke({{"medium", "oil"}, {"color", "red"}, {"points", p2}}), 2, "colour 'red'");
  expectStrokeError(withStroke({{"medium", "oil"}, {"tool", "airbrush"}, {"points", p2}}), 2, "airbrush");
  expectStrokeError(withStroke({{"medium", "oil"}, {"smear", "yes"}, {"points", p2}}), 2, "smear");
  expectStrokeError(withStroke({{"medium", "oil"}, {"seed", -3}, {"points", p2}}), 2, "seed");
  expectStrokeError(withStroke({{"medium", "oil"}, {"width", 0}, {"points", p2}}), 2, "width");
  expectStrokeError(withStroke({{"medium", "oil"}, {"points", p2}, {"svg", "M0 0 L 5 5"}}), 2, "exactly one");
  expectStrokeError(withStroke({{"medium", "oil"}, {"svg", "M0 0 A 1 1 0 0 0 5 5"}}), 2, "arc");
  expectStrokeError(withStroke({{"medium", "oil"}, {"svg", "M0 0 L 50 0 M 9 9 L 60 60"}}), 2, "one subpath");
  expectStrokeError(withStroke("not an object"), 2, "object");
}

TEST(Script, NonFiniteCoordinatesAreRefused) {
  // JSON text has no NaN; a document built in memory (an embedding app) can hold one.
  json j = json::parse(R"({"canvas": {"width": 10, "height": 10},
      "strokes": [{"medium": "oil", "points": [[0, 0], [5, 5]]}]})");
  j["strokes"][0]["points"][1][0] = std::numeric_limits<double>::quiet_NaN();
  expectStrokeError(j, 0, "not finite");
  j["strokes"][0]["points"][1][0] = std::numeric_limits<double>::infinity();
  expectStrokeError(j, 0, "not finite");
  // In a file, an overflowing number is refused by the parser, naming the file.
  const auto f = std::filesystem::temp_directory_path() / "rb_script_overflow.json";
  std::ofstream(f) << R"({"canvas": {"width": 10, "height": 10},
      "strokes": [{"medium": "oil", "points": [[0, 0], [1e999, 5]]}]})";
  try {
    loadScript(f);
    FAIL();
  } catch (const ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("rb_script_overflow.json"), std::string::npos) << e.what();
  }
}

TEST(Script, CanvasOutsideTheSizeLimitIsRefused) {
  for (int w : {0, -5, 16385, 100000}) {
    json j = validScript();
    j["canvas"]["width"] = w;
    try {
      parseScript(j);
      FAIL() << w;
    } catch (const ScriptError& e) {
      EXPECT_NE(std::string(e.what()).find("16384"), std::string::npos) << e.what();
    }
  }
  json ok = validScript();
  ok["canvas"]["width"] = 16384;
  EXPECT_NO_THROW(parseScript(ok));
}

TEST(Script, MalformedScriptsAreRefused) {
  EXPECT_THROW(parseScript(json::array()), ScriptError);
  EXPECT_THROW(parseScript(json{{"strokes", json::array()}}), ScriptError);
  EXPECT_THROW(parseScript(json{{"canvas", {{"width", 10}, {"height", 10}}}}), ScriptError);
  EXPECT_THROW(parseScript(json{{"canvas", {{"width", 10.5}, {"height", 10}}}, {"strokes", json::array()}}), ScriptError);
  json bg = validScript();
  bg["canvas"]["background"] = "#12345";
  EXPECT_THROW(parseScript(bg), ScriptError);
  json v = validScript();
  v["version"] = 2;
  EXPECT_THROW(parseScript(v), ScriptError);
}

TEST(Script, MalformedJsonFileNamesTheFile) {
  const auto dir = std::filesystem::temp_directory_path() / "rb_script_test";
  std::filesystem::create_directories(dir);
  const auto f = dir / "broken.json";
  std::ofstream(f) << "{\"canvas\": {\"width\": 10,";
  try {
    loadScript(f);
    FAIL();
  } catch (const ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("malformed JSON"), std::string::npos);
  }
  EXPECT_THROW(loadScript(dir / "missing.json"), ScriptError);
}

namespace {

TEST(Script, SmudgeToolAndSmearSwitchAreRead) {
  json j = validScript();
  j["strokes"].push_back({{"medium", "oil"}, {"tool", "smudge"}, {"points", {{0, 0}, {50, 0}}}});
  j["strokes"].push_back({{"medium", "oil"}, {"smear", false}, {"points", {{0, 0}, {50, 0}}}});
  const Script s = parseScript(j);
  EXPECT_EQ(s.strokes[0].tool, "paint");
  EXPECT_TRUE(s.strokes[0].smear);
  EXPECT_EQ(s.strokes[2].tool, "smudge");
  EXPECT_FALSE(s.strokes[3].smear);
}

TEST(Script, DryEntryTakesNoMediumAndNoPoints) {
  json j = validScript();
  j["strokes"].push_back({{"tool", "dry"}});
  const Script s = parseScript(j);
  ASSERT_EQ(s.strokes.size(), 3u);
  EXPECT_EQ(s.strokes[2].tool, "dry");
  EXPECT_TRUE(s.strokes[2].points.empty());
  expectStrokeError(withStroke({{"tool", "dry"}, {"points", {{0, 0}, {50, 0}}}}), 2, "takes no \"points\"");
  expectStrokeError(withStroke({{"tool", "dry"}, {"medium", "oil"}}), 2, "takes no \"medium\"");
  expectStrokeError(withStroke({{"medium", "oil"}, {"tool", "wet"}, {"points", {{0, 0}, {50, 0}}}}), 2, "\"dry\"");
}

}  // namespace

// Issue 18: tiny scripts that asked for huge work (74 s and 10.6 GB for a 116-byte SVG path)
// are refused while they are read, naming the limit.
namespace {
json oneStroke(const json& stroke, int w = 400, int h = 300) {
  json j = {{"canvas", {{"width", w}, {"height", h}}}, {"strokes", json::array({stroke})}};
  return j;
}
}  // namespace

TEST(ScriptBounds, FarControlPointInSvgIsRefusedBeforeFlattening) {
  const auto t0 = std::chrono::steady_clock::now();
  expectStrokeError(oneStroke({{"medium", "oil"}, {"svg", "M 10 10 Q 1e9 1e9 20 20"}}), 0,
                    "svg path: point (1e+09, 1e+09) of command 'Q' at offset 10 lies outside the canvas and a margin");
  EXPECT_THROW(parseSvgPath("M 10 10 Q 1e9 1e9 20 20"), ScriptError);  // standalone default bounds
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  // A curve bulging off the canvas within the margin is fine.
  EXPECT_NO_THROW(parseScript(oneStroke({{"medium", "oil"}, {"svg", "M 10 10 Q 600 -300 390 290"}})));
}

TEST(ScriptBounds, CoordinatesFarOffTheCanvasAreRefused) {
  expectStrokeError(oneStroke({{"medium", "oil"}, {"points", {{10, 10}, {3e9, 3e9}}}}), 0,
                    "point 1: (3e+09, 3e+09) lies outside x -400..800, y -400..700");
  EXPECT_NO_THROW(parseScript(oneStroke({{"medium", "oil"}, {"points", {{-300, 10}, {790, 650}}}})));
}

TEST(ScriptBounds, StrokeLongerThanTheLimitIsRefused) {
  json pts = json::array();
  for (int i = 0; i < 20000; ++i) pts.push_back({i % 2 ? 390 : 10, 10 + (i % 280)});  // a 380 px zigzag
  expectStrokeError(oneStroke({{"medium", "oil"}, {"points", pts}}), 0, "path is longer than 25000 px (the limit per stroke)");
}

TEST(ScriptBounds, ScriptLongerThanTheLimitIsRefusedNamingTheStroke) {
  json stroke = {{"medium", "oil"}, {"points", json::array()}};
  for (int i = 0; i < 60; ++i) stroke["points"].push_back({i % 2 ? 390 : 10, 150});  // 22,420 px
  json j = oneStroke(stroke);
  for (int k = 0; k < 30; ++k) j["strokes"].push_back(stroke);
  try {
    parseScript(j);
    FAIL() << "accepted";
  } catch (const ScriptError& e) {
    EXPECT_NE(std::string(e.what()).find("stroke 22: the strokes so far are"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("over the 500000 px limit per script"), std::string::npos) << e.what();
  }
}

TEST(ScriptBounds, SvgFlattenedPastThePointLimitIsRefused) {
  std::string d = "M 0 0";
  for (int i = 0; i < 60000; ++i) d += " L 1 1 L 0 0";
  expectStrokeError(oneStroke({{"medium", "oil"}, {"svg", d}}), 0, "more than 100000 points once curves are flattened");
}

TEST(ScriptBounds, HugeWidthTimesBrushSizeIsRefused) {
  expectStrokeError(oneStroke({{"medium", "oil"}, {"width", 900}, {"brush_size", 40}, {"points", {{10, 10}, {20, 20}}}}),
                    0, "over 2000 px");
}
