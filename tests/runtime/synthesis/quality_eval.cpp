// rb-quality-eval: the quality pass (issue 14, §5.2) on any library, for real scans and the
// sample media (not a test).
//   rb-quality-eval LIBRARY MEDIUM [--out DIR] [--width W] [--seed S] [--shift-weight W] [--max-shift S]
// Paints a straight stroke (10 widths) and an S-curve, piecewise and naive (one exemplar
// stretched along the whole path), each quick and with the quality pass, and reports the
// texture's autocorrelation length along the straight stroke (plain vs pass vs the piecewise
// stroke, whose pieces keep about their photographed scale), its fine energy, and the pass's
// CPU time. Writes DIR/<medium>-quality.png: the photographed exemplar the naive stroke
// stretches, then per row quick | high.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "index_data.hpp"
#include "realbrush/runtime/quality_pass.hpp"
#include "realbrush/runtime/synthesis.hpp"

using namespace realbrush::runtime;
namespace fs = std::filesystem;

namespace {

// Lag (px) where the mean normalized autocorrelation along rows of the detail (minus a blur
// of sigma `sigma`) falls to 1/2, over `box`.
double acLength(const cv::Mat& img, cv::Rect box, double sigma) {
  cv::Mat blur;
  cv::GaussianBlur(img, blur, cv::Size(0, 0), sigma);
  const cv::Mat detail = img - blur;
  const int maxlag = std::max(8, box.width / 3);
  std::vector<double> ac(static_cast<std::size_t>(maxlag + 1), 0.0);
  for (int y = box.y; y < box.br().y; ++y) {
    const float* r = detail.ptr<float>(y);
    double var = 0;
    for (int x = box.x; x < box.br().x; ++x) var += double(r[x]) * r[x];
    if (var <= 1e-12) continue;
    for (int lag = 0; lag <= maxlag; ++lag) {
      double s = 0;
      for (int x = box.x; x + lag < box.br().x; ++x) s += double(r[x]) * r[x + lag];
      ac[lag] += s / var;
    }
  }
  for (int lag = 1; lag <= maxlag; ++lag)
    if (ac[lag] / ac[0] < 0.5) {
      const double a = ac[lag - 1] / ac[0], b = ac[lag] / ac[0];
      return lag - 1 + (a - 0.5) / (a - b);
    }
  return maxlag;
}

double fineEnergy(const cv::Mat& img, cv::Rect box) {
  cv::Mat blur;
  cv::GaussianBlur(img, blur, cv::Size(0, 0), 1.5);
  cv::Scalar m, sd;
  cv::meanStdDev((img - blur)(box), m, sd);
  return sd[0] * sd[0];
}

// The opacity on white as an 8-bit image over `canvas`.
cv::Mat render(const SynthesizedStroke& s, cv::Size canvas) {
  cv::Mat out(canvas, CV_8U, cv::Scalar(255));
  const cv::Rect r = s.rect & cv::Rect({0, 0}, canvas);
  cv::Mat a;
  s.alpha(r - s.rect.tl()).convertTo(a, CV_8U, -255, 255);
  a.copyTo(out(r));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s LIBRARY MEDIUM [--out DIR] [--width W] [--seed S] [--shift-weight W] [--max-shift S]\n", argv[0]);
    return 2;
  }
  try {
    const fs::path lib_file = argv[1];
    const std::string medium = argv[2];
    fs::path out = "out/eval-quality";
    float width = 0;
    std::uint64_t seed = 1;
    QualityParams qp;
    for (int i = 3; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--out" && i + 1 < argc) out = argv[++i];
      else if (a == "--width" && i + 1 < argc) width = std::stof(argv[++i]);
      else if (a == "--seed" && i + 1 < argc) seed = std::stoull(argv[++i]);
      else if (a == "--shift-weight" && i + 1 < argc) qp.shift_weight = std::stof(argv[++i]);
      else if (a == "--max-shift" && i + 1 < argc) qp.max_shift = std::stof(argv[++i]);
      else throw std::runtime_error("unknown argument '" + a + "'");
    }
    fs::create_directories(out);
    const MediumIndex index = MediumIndex::load(lib_file, medium);
    if (width <= 0) width = index.typicalWidth();
    const float L = 10 * width;
    const cv::Size canvas(static_cast<int>(L + 3 * width), static_cast<int>(3 * width));
    StrokeQuery straight;
    for (int i = 0; i <= 100; ++i) straight.points.emplace_back(1.5f * width + L * i / 100.f, 1.5f * width);
    straight.width = width;
    straight.seed = seed;
    StrokeQuery curve = straight;
    curve.points.clear();
    for (int i = 0; i <= 100; ++i)
      curve.points.emplace_back(1.5f * width + L * i / 100.f,
                                1.5f * width + 0.6f * width * std::sin(6.2832f * i / 100.f));
    const cv::Rect box(static_cast<int>(1.5f * width + 0.2f * L), static_cast<int>(1.5f * width - 0.2f * width),
                       static_cast<int>(0.6f * L), std::max(1, static_cast<int>(0.4f * width)));
    const double sigma = std::max(4.0, width / 5.0);
    std::printf("%s / %s: width %.0f px, straight %.0f px; autocorrelation length along (detail sigma %.1f px), fine "
                "energy, in the middle 60%% x 40%% of the straight stroke\n",
                lib_file.filename().c_str(), medium.c_str(), width, L, sigma);
    std::vector<cv::Mat> rows;
    std::string naive_exemplar;
    for (const bool naive : {false, true}) {
      SynthesisParams sp;
      sp.naive = naive;
      for (const StrokeQuery* q : {&straight, &curve}) {
        SynthesizedStroke s = synthesizeStroke(index, *q, Rgb8(0, 0, 0), sp);
        if (naive && q == &straight && !s.segments.empty()) naive_exemplar = s.segments[0].exemplar;
        const cv::Mat quick = render(s, canvas);
        const SynthesizedStroke before = s;
        const std::clock_t c0 = std::clock();
        const QualityReport rep = refineStroke(index, s, seed, qp);
        const double cpu_ms = 1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC;
        const cv::Mat high = render(s, canvas);
        if (q == &straight) {
          cv::Mat a0, a1;
          quick.convertTo(a0, CV_32F, -1.0 / 255, 1.0);
          high.convertTo(a1, CV_32F, -1.0 / 255, 1.0);
          std::printf("  %-9s quick: ac %.2f px, fine %.5f | high: ac %.2f px, fine %.5f | pass %.0f ms CPU, %d patches, "
                      "%d/%d unmatched; %zu pieces, scale %.2f..%.2f\n",
                      naive ? "naive" : "piecewise", acLength(a0, box, sigma), fineEnergy(a0, box),
                      acLength(a1, box, sigma), fineEnergy(a1, box), cpu_ms, rep.patches, rep.unmatched, rep.searches,
                      before.segments.size(), before.segments.empty() ? 0.f : before.segments.front().scale,
                      before.segments.empty() ? 0.f : before.segments.back().scale);
        }
        cv::Mat row;
        cv::Mat gap(canvas.height, 8, CV_8U, cv::Scalar(200));
        cv::hconcat(std::vector<cv::Mat>{quick, gap, high}, row);
        rows.push_back(row);
      }
    }
    // The photographed exemplar the naive stroke stretches, its opacity as in the index.
    const auto& d = index.data();
    for (const auto& x : d.exemplars)
      if (x.summary.name == naive_exemplar && !x.photo_opacity.empty()) {
        cv::Mat ex = 255 - x.photo_opacity[0];
        const int w = rows[0].cols;
        const double f = std::min(1.0, std::min(double(w) / ex.cols, 2.0 * canvas.height / ex.rows));
        cv::resize(ex, ex, cv::Size(), f, f, cv::INTER_AREA);
        cv::Mat band(ex.rows + 8, w, CV_8U, cv::Scalar(255));
        ex.copyTo(band(cv::Rect(0, 4, ex.cols, ex.rows)));
        rows.insert(rows.begin(), band);
        std::printf("  naive stretches %s (%.0f px long, shown at %.2fx)\n", naive_exemplar.c_str(), x.summary.length, f);
      }
    cv::Mat sheet;
    cv::vconcat(rows, sheet);
    const fs::path png = out / (medium + "-quality.png");
    cv::imwrite(png.string(), sheet);
    std::printf("  wrote %s (rows: exemplar; piecewise straight, S; naive straight, S; quick left, quality right)\n",
                png.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rb-quality-eval: %s\n", e.what());
    return 1;
  }
}
