// Test support: the shape of a painted or photographed stroke measured from its mask and
// spine, the same way for both (issue 11: ends taper as the exemplars do, no straight cut).
#pragma once

#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>

#include <algorithm>
#include <string>

#include "realbrush/db/library.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/synthesis.hpp"

namespace realbrush::test {

struct StrokeShape {
  bool ok = false;       ///< false: the mask has no paint along the spine
  double length = 0;     ///< painted extent along the (extended) spine, px
  double mid_width = 0;  ///< median width over the middle fifth, px
  /// Width 3% of the painted length from the start / end, over mid_width.
  double start_ratio = 0, end_ratio = 0;
  /// RMS distance of each end's outline from its best straight line, over its middle 60%
  /// across, in units of mid_width: 0 for a square cut.
  double start_roughness = 0, end_roughness = 0;
  /// RMS of the side outlines' distance from their own smoothed course (over a width),
  /// over the middle 80% of the length, in units of mid_width: ragged sides score higher.
  double side_roughness = 0;
  /// Width per px along the painted extent, from its start to its end.
  std::vector<double> profile;
  /// Width `d` px from the start (or the end), over mid_width.
  double ratioFromStart(double d) const;
  double ratioFromEnd(double d) const;
};

/// `mask` CV_8UC1 (nonzero = paint) in the spine's coordinates; widths are measured along
/// the spine's normals out to `reach` px each side, and the spine is extended straight by
/// `reach` at both ends to find where the paint begins and ends.
StrokeShape measureStroke(const cv::Mat& mask, const runtime::Polyline& spine, double reach);

struct Range {
  double lo = 1e9, hi = -1e9;
  void add(double x) { lo = std::min(lo, x), hi = std::max(hi, x); }
};

/// A medium's exemplars measured as painted strokes are (silhouette = a quarter opacity).
struct ExemplarStats {
  std::vector<StrokeShape> shapes;
  Range ratio;                 ///< width 3% from an end over mid width, both ends
  double min_roughness = 1e9;  ///< the least ragged exemplar end
  /// The exemplars' range of width over mid width near their ends, read from 3% of each
  /// exemplar's own length to `widths` mid widths from its tip: 3% of a short stroke lies
  /// nearer its tip, in widths, than 3% of a long exemplar, and both are the same taper.
  Range ratioAt(double widths) const;
};
ExemplarStats exemplarStats(const db::Library& lib, const db::Medium& m, bool verbose = false);

/// The test strokes at width w: a straight drag, an S-curve, a quick flick (pressure
/// falling), a 3 px drag and a tap.
struct Named {
  std::string name;
  runtime::Polyline points;
  std::vector<float> pressure;
};
std::vector<Named> testStrokes(float w);

/// A synthesized stroke measured in its own frame (silhouette = a quarter opacity).
StrokeShape measure(const runtime::SynthesizedStroke& s, float w);

/// Pixels of a stroke's join zones (within `half_width` samples of a join between two of its
/// pieces) whose opacity is half-way (0.2..0.8), and the same count outside them: a cross-
/// dissolve of pieces that disagree (paint in one, paper in the other) lays such a ghost.
std::pair<int, int> halfOpaqueAtJoins(const runtime::SynthesizedStroke& s, float half_width);


}  // namespace realbrush::test
