// Spine suggestion on real flat-brush strokes against the spines marked by hand:
//   real_strokes_eval FIXTURE_DIR [--sheets DIR] [--out DIR]
// prints H/L per stroke (Hausdorff / marked length), the direction found, and the share
// within 5%; --sheets cuts each stroke from the whole sheet at full resolution; --out
// writes an overlay per stroke (marked green, suggested red, mask outline blue).
#include <cstdio>
#include <cstring>

#include "real_strokes.hpp"

using namespace realbrush;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FIXTURE_DIR [--sheets DIR] [--out DIR]\n", argv[0]);
    return 2;
  }
  std::filesystem::path dir = argv[1], sheets, out;
  int join = 3;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--sheets")) sheets = argv[i + 1];
    else if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    else if (!std::strcmp(argv[i], "--join")) join = std::atoi(argv[i + 1]);
  }
  if (!out.empty()) std::filesystem::create_directories(out);
  int n = 0, within = 0, right_way = 0, crossing = 0;
  double worst = 0;
  for (const auto& s : test::loadRealStrokes(dir, sheets)) {
    ++n;
    try {
      const cv::Mat mask = test::realStrokeMask(s.photo, join);
      const annotate::SpineSuggestion sug = annotate::suggestSpineFor(mask);
      const double L = runtime::polylineLength(s.spine);
      const double h = test::hausdorff(sug.spine, s.spine) / L;
      const bool fwd = cv::norm(sug.spine.front() - s.spine.front()) < cv::norm(sug.spine.front() - s.spine.back());
      within += h <= 0.05;
      right_way += fwd;
      worst = std::max(worst, h);
      int ribs = -1;
      try {
        ribs = test::ribCrossings(test::vectorizeAlong(mask, sug.spine));
      } catch (const std::exception& e) {
        std::printf("%-12s vectorize: %s\n", s.name.c_str(), e.what());
      }
      crossing += ribs != 0;
      std::printf("%-12s H/L %.3f %s  ribs crossing %d  direction %s (%s; ends %.2f / %.2f)\n", s.name.c_str(), h,
                  h <= 0.05 ? "ok  " : "OVER", ribs, fwd ? "right" : "WRONG", annotate::toString(sug.direction),
                  sug.front_coverage, sug.back_coverage);
      if (!out.empty()) cv::imwrite((out / (s.name + ".png")).string(), test::drawSpines(s.photo, mask, s.spine, sug.spine));
    } catch (const std::exception& e) {
      std::printf("%-12s failed: %s\n", s.name.c_str(), e.what());
    }
  }
  std::printf("within 5%%: %d/%d, worst H/L %.3f, direction right %d/%d, strokes whose ribs cross (or no ribs) %d\n",
              within, n, worst, right_way, n, crossing);
  return 0;
}
