// split_eval TRUTH.json IMAGE_DIR [OVERVIEW_DIR]: splits every image the truth file lists and
// scores it against the hand-marked strokes (split_truth.hpp). Exit 1 when any image fails.
// scripts/eval-split.sh runs it on the whole real sheets (../shared), never `make test`.
#include <chrono>
#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "split_truth.hpp"

namespace rc = realbrush::capture;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: split_eval TRUTH.json IMAGE_DIR [OVERVIEW_DIR]\n";
    return 2;
  }
  try {
    const auto truth = split_truth::readTruth(argv[1]);
    const std::filesystem::path dir = argv[2];
    bool all_ok = true;
    for (const auto& im : truth.images) {
      const cv::Mat img = cv::imread((dir / im.file).string(), cv::IMREAD_COLOR);
      if (img.empty()) throw std::runtime_error((dir / im.file).string() + ": cannot read");
      const auto t0 = std::chrono::steady_clock::now();
      const auto a = rc::analyseSheet(img);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const auto sc = split_truth::score(img, im, a, truth.ink_fraction);
      std::cout << im.file << ": " << (sc.ok() ? "PASS" : "FAIL") << " (" << s << " s, " << a.left_out.size()
                << " left out, grid " << (a.grid ? std::to_string(a.grid->cells.size()) + " cells" : "none") << ")\n  "
                << sc.summary() << "\n";
      all_ok = all_ok && sc.ok();
      if (argc > 3) {
        std::vector<std::string> names;
        for (std::size_t k = 0; k < a.strokes.size(); ++k) names.push_back(std::to_string(k + 1));
        const auto out = std::filesystem::path(argv[3]) / (std::filesystem::path(im.file).stem().string() + "-split.png");
        cv::imwrite(out.string(), rc::drawSplitOverview(img, a, names));
        // What the masks missed of the marked strokes, red on the photo.
        cv::Mat miss = img.clone();
        cv::Mat grown;
        cv::dilate(sc.missed, grown, cv::Mat());
        miss.setTo(cv::Scalar(0, 0, 255), grown);
        cv::imwrite((std::filesystem::path(argv[3]) / (std::filesystem::path(im.file).stem().string() + "-missed.png")).string(), miss);
      }
    }
    return all_ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "split_eval: " << e.what() << "\n";
    return 2;
  }
}
