// rb-eval coverage's inputs and drawing: .cyn pen recordings (a made-up one: the real
// HelpingHand files must never be committed) and a suggestion drawn into a sheet cell.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <opencv2/core.hpp>

#include "realbrush/eval/coverage.hpp"

using namespace realbrush::eval;
namespace fs = std::filesystem;

namespace {
fs::path writeTemp(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("rb_eval_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + name);
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST(EvalCoverage, ReadsACynRecordingScaledToTheCanvas) {
  const fs::path p = writeTemp("ok.cyn",
                               "#\nVersion 0.0\n#\n\nphotoshop 5\n1\nsome/file.txt\n\n2\nstroke 0\n3\n"
                               "0 0 0.1 0.2 0.5 10 0 0\n1 0.007 0.2 0.2 0.75 10 0 0\n2 0.014 0.3 0.25 1.5 10 0 0\n"
                               "stroke 1\n1\n0 0 0.5 0.5 0.1 0 0 0\n");
  const auto s = readCyn(p, 1000);
  ASSERT_EQ(s.size(), 2u);
  ASSERT_EQ(s[0].points.size(), 3u);
  EXPECT_NEAR(s[0].points[1].x, 200.f, 1e-3);
  EXPECT_NEAR(s[0].points[2].y, 250.f, 1e-3);
  EXPECT_FLOAT_EQ(s[0].pressure[1], 0.75f);
  EXPECT_FLOAT_EQ(s[0].pressure[2], 1.0f);  // clamped
  EXPECT_EQ(s[1].points.size(), 1u);
  fs::remove(p);
}

TEST(EvalCoverage, AMalformedCynNamesTheFileAndLine) {
  const fs::path p = writeTemp("bad.cyn", "1\nstroke 0\n3\n0 0 0.1 0.2 0.5 0 0 0\n1 0 nope\n");
  try {
    readCyn(p);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p.filename().string() + ":5"), std::string::npos) << e.what();
  }
  const fs::path q = writeTemp("short.cyn", "1\nstroke 0\n3\n0 0 0.1 0.2 0.5 0 0 0\n");
  EXPECT_THROW(readCyn(q), std::runtime_error);
  const fs::path r = writeTemp("none.cyn", "hello\n");
  EXPECT_THROW(readCyn(r), std::runtime_error);
  fs::remove(p);
  fs::remove(q);
  fs::remove(r);
}

TEST(EvalCoverage, ASuggestionIsDrawnFaintlyInsideItsCell) {
  cv::Mat sheet(600, 800, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect cell(100, 100, 300, 200);
  Suggestion s;
  s.width = 20;
  s.length = 400;
  s.turning_deg = 120;
  drawSuggestion(sheet, cell, s, 1);
  cv::Mat grey;
  cv::extractChannel(sheet, grey, 0);
  const cv::Mat inside = grey(cell), outside = grey.clone();
  outside(cell).setTo(255);
  EXPECT_GT(cv::countNonZero(inside < 250), 500);    // something drawn in the cell
  EXPECT_EQ(cv::countNonZero(outside < 250), 0);     // nothing outside it
  double mn = 0;
  cv::minMaxLoc(inside, &mn);
  EXPECT_GT(mn, 90);  // faint: never black, the painter paints over it
}
