#include "realbrush/eval/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace realbrush::eval {

namespace fs = std::filesystem;

void writeFileAtomically(const fs::path& file, const std::string& bytes) {
  const fs::path tmp = file.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(file.string() + ": cannot be written");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error(file.string() + ": write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(file.string() + ": cannot be replaced: " + ec.message());
  }
}

void writePngAtomically(const fs::path& file, const cv::Mat& image) {
  std::vector<uchar> buf;
  if (image.empty() || !cv::imencode(".png", image, buf))
    throw std::runtime_error(file.string() + ": the image cannot be encoded as PNG");
  writeFileAtomically(file, std::string(buf.begin(), buf.end()));
}

namespace {

std::string pct(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f%%", 100 * x);
  return b;
}

std::string interval(const Accuracy& a) {
  char b[96];
  std::snprintf(b, sizeof b, "%.1f%% [%.1f, %.1f]", 100 * a.mean, 100 * a.low, 100 * a.high);
  return b;
}

// The features that gave a condition away most (largest mean z^2 excess over the real one).
std::vector<std::pair<std::string, double>> topGiveaways(const RealismReport& r, int c, int k = 3) {
  std::vector<std::pair<std::string, double>> v;
  const auto& names = featureNames();
  for (std::size_t i = 0; i < names.size() && i < r.giveaway[c].size(); ++i) v.emplace_back(names[i], r.giveaway[c][i]);
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  if (static_cast<int>(v.size()) > k) v.resize(k);
  return v;
}

// Table 1 (people): single stroke 49% / 63%, smearing 64% / 93%, smudging 60% / 98%.
const char* paperFigure(Study s, int c) {
  static const char* const fig[3][2] = {{"49%", "63%"}, {"64%", "93%"}, {"60%", "98%"}};
  return c < 2 ? fig[static_cast<int>(s)][c] : "-";
}

}  // namespace

std::string realismSummary(const RealismReport& r) {
  std::ostringstream o;
  int ok = 0, failed = 0;
  for (const auto& t : r.targets) (t.error.empty() ? ok : failed)++;
  o << "medium " << studyLabel(r) << ": " << ok << " targets repainted hold-one-out";
  if (failed) o << ", " << failed << " could not be";
  o << " (" << std::lround(r.seconds) << " s)\n";
  o << "  observer accuracy (50% = indistinguishable), 95% bootstrap interval over targets:\n";
  for (int c = 0; c < kConditions; ++c) {
    const Accuracy& a = r.accuracy[c];
    if (a.trials == 0) continue;  // not measured (--control-only)
    char line[256];
    std::snprintf(line, sizeof line, "  %-26s %s  (%d targets, %d trials)", toString(static_cast<Condition>(c)),
                  interval(a).c_str(), a.targets, a.trials);
    o << line;
    if (c != static_cast<int>(Condition::Control)) {
      o << "  given away by:";
      for (const auto& [n, v] : topGiveaways(r, c, 2)) {
        char g[80];
        std::snprintf(g, sizeof g, " %s (%+.1f)", n.c_str(), v);
        o << g;
      }
    }
    o << "\n";
  }
  for (const auto& t : r.targets)
    if (!t.error.empty()) o << "  not repainted: " << t.name << ": " << t.error << "\n";
  return o.str();
}

std::string realismTable(const std::vector<RealismReport>& reports) {
  std::ostringstream o;
  o << "| medium | condition | observer accuracy [95% CI] | targets | trials | paper (Table 1, people) | "
       "given away by (mean z² excess) |\n";
  o << "|---|---|---|---|---|---|---|\n";
  for (const auto& r : reports)
    for (int c = 0; c < kConditions; ++c) {
      const Accuracy& a = r.accuracy[c];
      if (a.trials == 0) continue;
      o << "| " << studyLabel(r) << " | " << toString(static_cast<Condition>(c)) << " | " << interval(a) << " | "
        << a.targets << " | " << a.trials << " | " << paperFigure(r.study, c) << " | ";
      if (c != static_cast<int>(Condition::Control)) {
        bool first = true;
        for (const auto& [n, v] : topGiveaways(r, c, 3)) {
          char g[80];
          std::snprintf(g, sizeof g, "%s%s %+.1f", first ? "" : ", ", n.c_str(), v);
          o << g;
          first = false;
        }
      }
      o << " |\n";
    }
  return o.str();
}

void writeRealismReport(const std::vector<RealismReport>& reports, const fs::path& dir, const std::string& title) {
  fs::create_directories(dir);
  std::ostringstream md;
  md << "# Realism study (automatic observer)\n\n" << title << "\n\n";
  md << "Contact sheets (per target: real | RealBrush | naive, grey, same scale and framing):\n\n";
  for (const auto& r : reports) {
    const cv::Mat sheet = contactSheet(r);
    if (sheet.empty()) continue;
    const std::string name = "contact-" + studyKey(r) + ".png";
    writePngAtomically(dir / name, sheet);
    md << "- [" << studyLabel(r) << "](" << name << ")\n";
  }
  md << "\n## Accuracy\n\nShare of trials in which the observer picked the real stroke out of a pair "
        "(real T vs candidate), shown a guide of other real strokes of the medium. 50% = it cannot tell; "
        "read the rows against the control (T vs T resampled on another grid).\n\n";
  md << realismTable(reports);
  md << "\n## Per target\n\n| medium | target | RealBrush pieces | RealBrush | naive | filter | control |\n"
        "|---|---|---|---|---|---|---|\n";
  nlohmann::json js = nlohmann::json::array();
  for (const auto& r : reports) {
    nlohmann::json jm;
    jm["medium"] = r.medium;
    jm["study"] = toString(r.study);
    jm["seconds"] = r.seconds;
    for (int c = 0; c < kConditions; ++c) {
      const Accuracy& a = r.accuracy[c];
      jm["accuracy"][toString(static_cast<Condition>(c))] = {
          {"mean", a.mean}, {"low", a.low}, {"high", a.high}, {"targets", a.targets}, {"trials", a.trials}};
    }
    for (const auto& t : r.targets) {
      md << "| " << studyLabel(r) << " | " << t.name << " | ";
      if (!t.error.empty()) {
        md << "not repainted: " << t.error << " | | | | |\n";
        continue;
      }
      md << t.segments;
      for (int c = 0; c < kConditions; ++c) {
        const auto& v = t.correct[c];
        md << " | " << pct(v.empty() ? 0 : double(std::accumulate(v.begin(), v.end(), 0)) / v.size());
      }
      md << " |\n";
    }
    js.push_back(jm);
  }
  md << "\nThe observer, its statistics and how it was validated: eval/README.md.\n";
  writeFileAtomically(dir / "realism.md", md.str());
  writeFileAtomically(dir / "realism.json", js.dump(2) + "\n");
}

std::string coverageSummary(const CoverageReport& r) {
  std::ostringstream o;
  char b[320];
  o << "medium " << r.medium << ": " << r.exemplars << " shape exemplars, " << r.query_strokes
    << " query strokes (typical width " << std::lround(r.typical_width) << " px)\n";
  o << "  feature            library 5/50/95%         queries 5/50/95%        queries outside the library's 2..98%\n";
  for (const Spread& s : r.spreads) {
    std::snprintf(b, sizeof b, "  %-18s %7.1f %7.1f %7.1f   %7.1f %7.1f %7.1f   %s (%s below, %s above)  [%s]\n",
                  s.feature.c_str(), s.lib[0], s.lib[2], s.lib[4], s.query[0], s.query[2], s.query[4],
                  pct(s.outside).c_str(), pct(s.below).c_str(), pct(s.above).c_str(), s.unit.c_str());
    o << b;
  }
  const PieceStats& p = r.pieces;
  std::snprintf(b, sizeof b,
                "  DP: %d strokes painted (%d refused), %d pieces, median piece %.0f samples, %s of pieces <= 3 "
                "samples, stretch median %.2f p90 %.2f, %s of samples repeat a range, one range stamped up to %.0f "
                "times\n",
                p.strokes - p.failed, p.failed, p.pieces, p.median_piece, pct(p.short_share).c_str(), p.median_stretch,
                p.p90_stretch, pct(p.repeated_share).c_str(), p.max_run_repeats);
  o << b;
  for (const auto& e : p.errors) o << "    refused: " << e << "\n";
  if (r.suggestions.empty()) o << "  no gap found: the queries fall inside the library's spread\n";
  int k = 1;
  for (const Suggestion& s : r.suggestions) {
    std::snprintf(b, sizeof b, "  photograph #%d: %s%.0f px wide, %.0f px long%s  <- %s\n", k++, s.dab ? "dabs, " : "",
                  s.width, s.length,
                  (!s.dab && s.turning_deg > 1) ? (", arc of " + std::to_string(int(s.turning_deg)) + " deg").c_str()
                                                : "",
                  s.why.c_str());
    o << b;
  }
  return o.str();
}

void writeCoverageReport(const CoverageReport& r, const fs::path& dir, const std::string& title,
                         const std::string& sheet_png) {
  fs::create_directories(dir);
  const std::string plot = "coverage-" + r.medium + ".png";
  writePngAtomically(dir / plot, coveragePlot(r));
  std::ostringstream md;
  md << "# Coverage: " << r.medium << "\n\n" << title << "\n\n";
  if (!sheet_png.empty()) md << "Capture sheet with the suggested strokes: [" << sheet_png << "](" << sheet_png << ")\n\n";
  md << "![width vs curvature](" << plot << ")\n\n```\n" << coverageSummary(r) << "```\n";
  writeFileAtomically(dir / ("coverage-" + r.medium + ".md"), md.str());
}

}  // namespace realbrush::eval
