// Spine suggestion on real flat-brush strokes against the spines marked by hand:
//   real_strokes_eval FIXTURE_DIR [--sheets DIR] [--out DIR] [--quality]
// prints H/L per stroke (Hausdorff / marked length), the direction found, and the share
// within 5%; --sheets cuts each stroke from the whole sheet at full resolution; --out
// writes an overlay per stroke (marked green, suggested red, mask outline blue); --quality
// extracts each stroke as rb-annotate does with the suggested spine, the hand-marked one and
// that one moved along an edge, and prints whether it is suspect and why.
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
  bool quality = false;
  for (int i = 2; i < argc; ++i)
    if (!std::strcmp(argv[i], "--quality")) quality = true;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--quality")) { --i; continue; }
    if (!std::strcmp(argv[i], "--sheets")) sheets = argv[i + 1];
    else if (!std::strcmp(argv[i], "--out")) out = argv[i + 1];
    else if (!std::strcmp(argv[i], "--join")) join = std::atoi(argv[i + 1]);
  }
  if (!out.empty()) std::filesystem::create_directories(out);
  int n = 0, within = 0, right_way = 0, crossing = 0;
  int q_n = 0, q_sug = 0, q_hand = 0, q_edge = 0, q_edge_n = 0;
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
      // Each end of the suggestion against the mark's: along (+ beyond the mark's end) and
      // across its end tangent, in shares of L.
      auto endOffset = [&](bool front) {
        const runtime::Polyline m = runtime::resampleBySpacing(s.spine, 1.0);
        const cv::Point2f me = front ? m.front() : m.back();
        const cv::Point2f mf = front ? m[std::min<size_t>(10, m.size() - 1)] : m[m.size() - 1 - std::min<size_t>(10, m.size() - 1)];
        const cv::Point2f se = (front == fwd) ? sug.spine.front() : sug.spine.back();
        cv::Point2f d = me - mf;
        d *= float(1.0 / std::max(1e-6, cv::norm(d)));
        const cv::Point2f o = se - me;
        return cv::Point2f(o.dot(d) / float(L), (o.x * d.y - o.y * d.x) / float(L));
      };
      const cv::Point2f ef = endOffset(true), eb = endOffset(false);
      std::printf("%-12s   ends: start along %+.3f across %+.3f, end along %+.3f across %+.3f\n", s.name.c_str(), ef.x, ef.y,
                  eb.x, eb.y);
      // Where the two part most: the worst point's place along the marked spine (0 = its start).
      const test::Parting part = test::worstParting(sug.spine, s.spine);
      std::printf("%-12s H/L %.3f %s  %s  worst at %.2f of the mark (%s)  ribs crossing %d  direction %s (%s; ends %.2f / %.2f)\n",
                  s.name.c_str(), h, h <= 0.05 ? "ok  " : "OVER", sug.principal_curve ? "curve" : "skel ", part.at,
                  part.mark_far ? "mark far from it" : "it far from the mark", ribs, fwd ? "right" : "WRONG",
                  annotate::toString(sug.direction), sug.front_coverage, sug.back_coverage);
      if (quality) {
        // Extraction as rb-annotate does it, on the whole crop: with no spine (the suggestion),
        // with the hand-marked one, and with the hand-marked one moved 0.4 of the width to one
        // side (along an edge: it must be suspect).
        auto suspectOf = [&](const runtime::Polyline& spine) -> std::string {
          db::Annotation a;
          a.region = cv::Rect(0, 0, s.photo.cols, s.photo.rows);
          a.spine.assign(spine.begin(), spine.end());
          try {
            const annotate::ShapeResult r = annotate::extractShape(s.photo, a);
            return r.stroke.quality.suspect.empty() ? "ok" : "SUSPECT: " + r.stroke.quality.suspect;
          } catch (const std::exception& e) {
            return std::string("failed: ") + e.what();
          }
        };
        runtime::Polyline edge = runtime::resampleBySpacing(s.spine, 2.0);
        {
          const runtime::Polyline m = edge;
          for (size_t i = 0; i < m.size(); ++i) {
            cv::Point2f d = m[std::min(i + 1, m.size() - 1)] - m[i > 0 ? i - 1 : 0];
            d *= float(1.0 / std::max(1e-6, cv::norm(d)));
            edge[i] = m[i] + float(0.4 * sug.width) * cv::Point2f(-d.y, d.x);
          }
        }
        const std::string qs = suspectOf({}), qh = suspectOf(s.spine), qe = suspectOf(edge);
        ++q_n;
        q_sug += qs != "ok";
        q_hand += qh != "ok";
        if (qe.rfind("failed", 0) != 0) {
          ++q_edge_n;
          q_edge += qe != "ok";
        }
        std::printf("%-12s   quality: suggested %s\n%-12s            hand-marked %s\n%-12s            along an edge %s\n",
                    s.name.c_str(), qs.c_str(), "", qh.c_str(), "", qe.c_str());
      }
      if (!out.empty()) cv::imwrite((out / (s.name + ".png")).string(), test::drawSpines(s.photo, test::realStrokeMask(s.photo, join, true), s.spine, sug.spine, test::realStrokeRaw(s.photo)));
    } catch (const std::exception& e) {
      std::printf("%-12s failed: %s\n", s.name.c_str(), e.what());
    }
  }
  std::printf("within 5%%: %d/%d, worst H/L %.3f, direction right %d/%d, strokes whose ribs cross (or no ribs) %d\n",
              within, n, worst, right_way, n, crossing);
  if (quality)
    std::printf("suspect or failed: with the suggested spine %d/%d, with the hand-marked one %d/%d; "
                "the hand-marked one moved along an edge: suspect %d/%d (extracted)\n",
                q_sug, q_n, q_hand, q_n, q_edge, q_edge_n);
  return 0;
}
