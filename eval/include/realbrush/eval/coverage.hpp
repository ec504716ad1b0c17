// A library's coverage (eval/README.md): how its shape exemplars' samples spread over the
// matching features (width, turning, stroke length, end shapes), where queries from real pen
// paths fall outside that spread, what the DP did with them (piece lengths, stretch,
// repeated pieces), and which strokes to photograph next.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "realbrush/runtime/geometry.hpp"

namespace realbrush::db {
class Library;
}

namespace realbrush::eval {

/// One recorded pen stroke, canvas px, pressure 0..1 per point (may be empty).
struct PenStroke {
  runtime::Polyline points;
  std::vector<float> pressure;
};

/// Reads a HelpingHand .cyn recording (header, stroke count, then per stroke "stroke i", N and
/// N rows "idx time x y pressure rotation tiltX tiltY"); x,y (0..1) are scaled by canvas_px.
/// Throws std::runtime_error naming the file and line on malformed input.
std::vector<PenStroke> readCyn(const std::filesystem::path& file, double canvas_px = 1000);
/// The paint strokes of an rb-paint script (runtime/README.md) of any medium.
std::vector<PenStroke> readScriptStrokes(const std::filesystem::path& file);
/// By extension: .cyn, else a script.
std::vector<PenStroke> readPenPaths(const std::filesystem::path& file, double canvas_px = 1000);

/// Quantiles (5, 25, 50, 75, 95 %) of a feature over samples.
struct Spread {
  std::string feature, unit;
  double lib[5] = {}, query[5] = {};
  double lib_lo = 0, lib_hi = 0;  ///< the library's 2..98 % range
  double outside = 0;             ///< share of query samples outside that range
  double below = 0, above = 0;    ///< ... of which below / above it
};

/// A stroke to photograph next: what the queries need and the library lacks.
struct Suggestion {
  std::string why;
  double width = 0, length = 0;  ///< px, as the library's exemplars are measured
  double turning_deg = 0;        ///< total turning of the stroke, degrees (arc)
  bool dab = false;              ///< a short dab (length about its width)
  double query_share = 0, library_share = 0;
};

struct PieceStats {
  int strokes = 0, failed = 0;
  int pieces = 0;
  double median_piece = 0;       ///< samples
  double short_share = 0;        ///< pieces of <= 3 samples, share of pieces
  double median_stretch = 0, p90_stretch = 0;  ///< query span / exemplar span
  double repeated_share = 0;     ///< query samples covered by an exemplar range the stroke already used
  double max_run_repeats = 0;    ///< most times one exemplar range is stamped within one stroke
  std::vector<std::string> errors;
};

struct CoverageReport {
  std::string medium;
  int exemplars = 0;
  int query_strokes = 0;
  float typical_width = 0;
  std::vector<Spread> spreads;
  PieceStats pieces;
  std::vector<Suggestion> suggestions;
  /// Per sample: (width, |curvature| per 100 px) of library and queries, for the scatter plot.
  std::vector<std::pair<float, float>> lib_points, query_points;
};

struct CoverageParams {
  int version = 1;
  int max_strokes = 80;   ///< queries painted for the DP statistics (evenly picked)
  std::uint64_t seed = 1;
};

/// Throws runtime::IndexError for an unknown medium.
CoverageReport runCoverage(const db::Library& library, const std::string& medium,
                           const std::vector<PenStroke>& paths, const CoverageParams& params = {});

/// Scatter of width vs curvature: library grey, queries red (BGR, 8-bit).
cv::Mat coveragePlot(const CoverageReport& r, int size = 520);
/// Draws suggestion `s` as a faint stroke fitted into `cell` of `sheet` (BGR 8-bit).
void drawSuggestion(cv::Mat& sheet, const cv::Rect& cell, const Suggestion& s, int number);

}  // namespace realbrush::eval
