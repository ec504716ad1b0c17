// Spine suggestion on real flat-brush strokes (crops of the MIT scans in tests/data/real-strokes,
// spines marked by hand; README there). Prints every stroke's error; the floors below are what
// the suggestion holds today against the second-pass marks (16/34 within 5%, 22/34 within 10%,
// 31/34 the right way round, worst 0.27), under issue 12's bar (>= 90% within 5%), which it does
// not meet: see docs/real-strokes-spines.md.
#include <cstdio>

#include <gtest/gtest.h>

#include "real_strokes.hpp"

using namespace realbrush;

#ifndef RB_REAL_STROKES_DIR
#error "RB_REAL_STROKES_DIR must name tests/data/real-strokes"
#endif

TEST(RealStrokes, SuggestedSpinesFollowTheHandMarkedOnesAndTheirRibsNeverCross) {
  const auto strokes = test::loadRealStrokes(RB_REAL_STROKES_DIR);
  ASSERT_GE(strokes.size(), 30u);
  int within5 = 0, within10 = 0, right_way = 0, guessed = 0, refused = 0;
  for (const auto& s : strokes) {
    SCOPED_TRACE(s.name);
    const cv::Mat mask = test::realStrokeMask(s.photo);
    const annotate::SpineSuggestion sug = annotate::suggestSpineFor(mask);
    ASSERT_GE(sug.spine.size(), 2u);
    const double h = test::hausdorff(sug.spine, s.spine) / runtime::polylineLength(s.spine);
    const bool fwd = cv::norm(sug.spine.front() - s.spine.front()) < cv::norm(sug.spine.front() - s.spine.back());
    within5 += h <= 0.05;
    within10 += h <= 0.10;
    right_way += fwd;
    guessed += sug.direction == annotate::SpineDirection::Guess;
    // Where vectorize takes the suggestion, its ribs never cross. It refuses a spine that
    // crosses a dry stroke's paper gaps (its outline is the mask closed by 7 px only).
    try {
      EXPECT_EQ(test::ribCrossings(test::vectorizeAlong(mask, sug.spine)), 0) << "ribs cross";
    } catch (const runtime::GeometryError& e) {
      ++refused;
      std::printf("%-12s vectorize refuses the suggestion: %s\n", s.name.c_str(), e.what());
    }
    std::printf("%-12s H/L %.3f%s  direction %s (%s)\n", s.name.c_str(), h, h <= 0.05 ? "" : " (over 5%)",
                fwd ? "as marked" : "REVERSED", annotate::toString(sug.direction));
  }
  const int n = static_cast<int>(strokes.size());
  std::printf("within 5%%: %d/%d, within 10%%: %d/%d, direction as marked %d/%d (%d guessed), vectorize refused %d\n",
              within5, n, within10, n, right_way, n, guessed, refused);
  EXPECT_GE(within10 * 10, n * 6) << "60% of the strokes within 10% of their length";
  EXPECT_GE(within5 * 4, n) << "a quarter within 5%";
  EXPECT_LE(refused * 5, n) << "vectorize takes the suggestion on 80%";
  EXPECT_GE(right_way * 10, n * 8) << "direction as marked (dense end first) on 80%";
}
