#include "realbrush/eval/coverage.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/db/library.hpp"
#include "realbrush/eval/realism.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/script.hpp"
#include "realbrush/runtime/synthesis.hpp"

namespace realbrush::eval {

namespace rt = realbrush::runtime;

namespace {

double quantileOf(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

// |curvature| per sample, degrees of turning per 100 px, over a window of +-2 samples.
std::vector<double> curvatures(const rt::Polyline& p) {
  std::vector<double> k(p.size(), 0.0);
  const int n = static_cast<int>(p.size());
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - 2), b = std::min(n - 1, i + 2);
    if (a == i || b == i) continue;
    const cv::Point2f d1 = p[i] - p[a], d2 = p[b] - p[i];
    const double l1 = std::hypot(d1.x, d1.y), l2 = std::hypot(d2.x, d2.y);
    if (l1 < 1e-6 || l2 < 1e-6) continue;
    const double ang = std::abs(std::atan2(d1.x * d2.y - d1.y * d2.x, d1.x * d2.x + d1.y * d2.y));
    k[i] = ang * 180.0 / CV_PI / (0.5 * (l1 + l2)) * 100.0;
  }
  return k;
}

double totalTurningDeg(const rt::Polyline& p) {
  double t = 0;
  for (std::size_t i = 1; i + 1 < p.size(); ++i) {
    const cv::Point2f d1 = p[i] - p[i - 1], d2 = p[i + 1] - p[i];
    t += std::abs(std::atan2(d1.x * d2.y - d1.y * d2.x, d1.x * d2.x + d1.y * d2.y));
  }
  return t * 180.0 / CV_PI;
}

double endTaper(const std::vector<float>& w) {
  if (w.size() < 5) return std::nan("");
  std::vector<double> v(w.begin(), w.end());
  const double mid = quantileOf(v, 0.5);
  if (mid <= 0) return std::nan("");
  const std::size_t e = std::max<std::size_t>(1, w.size() / 10);
  return 0.5 * (w[e] + w[w.size() - 1 - e]) / mid;
}

std::string trimmed(std::string s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

Spread spreadOf(const std::string& name, const std::string& unit, const std::vector<double>& lib,
                const std::vector<double>& query) {
  Spread s;
  s.feature = name;
  s.unit = unit;
  const double qs[5] = {0.05, 0.25, 0.5, 0.75, 0.95};
  for (int i = 0; i < 5; ++i) {
    s.lib[i] = quantileOf(lib, qs[i]);
    s.query[i] = quantileOf(query, qs[i]);
  }
  s.lib_lo = quantileOf(lib, 0.02);
  s.lib_hi = quantileOf(lib, 0.98);
  int below = 0, above = 0;
  for (double x : query) {
    if (x < s.lib_lo) ++below;
    if (x > s.lib_hi) ++above;
  }
  if (!query.empty()) {
    s.below = double(below) / query.size();
    s.above = double(above) / query.size();
    s.outside = s.below + s.above;
  }
  return s;
}

}  // namespace

std::vector<PenStroke> readCyn(const std::filesystem::path& file, double canvas_px) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot be read");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) {
    lines.push_back(trimmed(l));
    if (lines.size() > 5000000) throw std::runtime_error(file.string() + ": too many lines");
  }
  std::size_t i = 0;
  while (i < lines.size() && lines[i].rfind("stroke ", 0) != 0) ++i;
  if (i == lines.size()) throw std::runtime_error(file.string() + ": no 'stroke' line (not a .cyn recording)");
  std::vector<PenStroke> out;
  while (i < lines.size()) {
    if (lines[i].empty()) {
      ++i;
      continue;
    }
    if (lines[i].rfind("stroke ", 0) != 0)
      throw std::runtime_error(file.string() + ":" + std::to_string(i + 1) + ": expected 'stroke N', got '" +
                               lines[i].substr(0, 40) + "'");
    if (++i >= lines.size()) throw std::runtime_error(file.string() + ": stroke without a sample count at the end");
    long n = -1;
    try {
      n = std::stol(lines[i]);
    } catch (const std::exception&) {
      n = -1;
    }
    if (n < 0 || n > 1000000)
      throw std::runtime_error(file.string() + ":" + std::to_string(i + 1) + ": bad sample count '" + lines[i] + "'");
    ++i;
    PenStroke s;
    for (long k = 0; k < n; ++k, ++i) {
      if (i >= lines.size()) throw std::runtime_error(file.string() + ": the file ends inside a stroke");
      std::istringstream row(lines[i]);
      double idx, t, x, y, p;
      if (!(row >> idx >> t >> x >> y >> p) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(p))
        throw std::runtime_error(file.string() + ":" + std::to_string(i + 1) + ": expected 'idx time x y pressure ...'");
      s.points.emplace_back(static_cast<float>(x * canvas_px), static_cast<float>(y * canvas_px));
      s.pressure.push_back(static_cast<float>(std::clamp(p, 0.0, 1.0)));
    }
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<PenStroke> readScriptStrokes(const std::filesystem::path& file) {
  const rt::Script sc = rt::loadScript(file);
  std::vector<PenStroke> out;
  for (const auto& s : sc.strokes)
    if (s.tool == "paint" && s.points.size() >= 1) out.push_back({s.points, s.pressure});
  return out;
}

std::vector<PenStroke> readPenPaths(const std::filesystem::path& file, double canvas_px) {
  if (file.extension() == ".cyn") return readCyn(file, canvas_px);
  return readScriptStrokes(file);
}

CoverageReport runCoverage(const db::Library& library, const std::string& medium,
                           const std::vector<PenStroke>& paths, const CoverageParams& params) {
  CoverageReport rep;
  rep.medium = medium;
  const rt::MediumIndex index = rt::MediumIndex::load(library, medium);
  rep.typical_width = index.typicalWidth();
  const std::vector<ShapeTarget> lib = loadShapeTargets(library, medium, 0);
  rep.exemplars = static_cast<int>(lib.size());

  std::vector<double> lw, lk, llen, lturn, ltaper, paint_ratio;
  for (const ShapeTarget& t : lib) {
    const auto k = curvatures(t.spine);
    for (std::size_t i = 0; i < t.spine.size(); ++i) {
      lw.push_back(t.rib_widths[i]);
      lk.push_back(k[i]);
      rep.lib_points.emplace_back(t.rib_widths[i], static_cast<float>(k[i]));
      if (t.rib_widths[i] > 0) paint_ratio.push_back(t.paint_widths[i] / t.rib_widths[i]);
    }
    llen.push_back(rt::polylineLength(t.spine));
    lturn.push_back(totalTurningDeg(t.spine));
    ltaper.push_back(endTaper(t.paint_widths));
  }
  const double fraction = paint_ratio.empty() ? 1.0 : quantileOf(paint_ratio, 0.5);

  // Queries as synthesis sees them (its smoothed spine and widths), and what the DP did.
  std::vector<double> qw, qk, qlen, qturn, qtaper, piece, stretch;
  long samples = 0, repeated = 0;
  std::vector<int> picks;
  const int n = static_cast<int>(paths.size());
  const int m = std::min(n, std::max(1, params.max_strokes));
  for (int i = 0; i < m; ++i) picks.push_back(static_cast<int>(std::floor(double(i) * n / m)));
  for (int pi : picks) {
    const PenStroke& ps = paths[pi];
    rt::StrokeQuery q;
    q.points = ps.points;
    q.pressure = ps.pressure;
    q.seed = params.seed + pi;
    ++rep.pieces.strokes;
    try {
      const rt::SynthesizedStroke s = rt::synthesizeStroke(index, q, rt::Rgb8(0, 0, 0));
      const rt::Polyline sp = s.shape.spine();
      const std::vector<float> w = s.shape.widths();
      const auto k = curvatures(sp);
      for (std::size_t j = 0; j < sp.size(); ++j) {
        qw.push_back(w[j]);
        qk.push_back(k[j]);
        rep.query_points.emplace_back(w[j], static_cast<float>(k[j]));
      }
      qlen.push_back(rt::polylineLength(sp));
      qturn.push_back(totalTurningDeg(sp));
      qtaper.push_back(endTaper(w));
      std::map<std::int64_t, std::vector<std::pair<float, float>>> used;
      std::map<std::pair<std::int64_t, int>, int> stamps;
      for (const rt::SegmentTrace& seg : s.segments) {
        const int len = seg.query_last - seg.query_first + 1;
        piece.push_back(len);
        ++rep.pieces.pieces;
        const float e0 = std::min(seg.exemplar_first, seg.exemplar_last);
        const float e1 = std::max(seg.exemplar_first, seg.exemplar_last);
        if (e1 - e0 > 0.5f) stretch.push_back(double(len - 1) / (e1 - e0));
        samples += len;
        bool rep_here = false;
        for (const auto& [a, b] : used[seg.exemplar_id])
          if (std::min(b, e1) - std::max(a, e0) > 0.5f) rep_here = true;
        if (rep_here) repeated += len;
        used[seg.exemplar_id].emplace_back(e0, e1);
        const int c = ++stamps[{seg.exemplar_id, static_cast<int>(std::lround(e0))}];
        rep.pieces.max_run_repeats = std::max<double>(rep.pieces.max_run_repeats, c);
      }
    } catch (const std::exception& e) {
      ++rep.pieces.failed;
      if (rep.pieces.errors.size() < 8)
        rep.pieces.errors.push_back("stroke " + std::to_string(pi) + " (" + std::to_string(ps.points.size()) +
                                    " points): " + e.what());
      // A stroke synthesis refused still counts as a query: its raw length.
      if (ps.points.size() >= 1) qlen.push_back(ps.points.size() >= 2 ? rt::polylineLength(ps.points) : 0.0);
    }
  }
  rep.query_strokes = m;
  rep.pieces.median_piece = quantileOf(piece, 0.5);
  if (!piece.empty())
    rep.pieces.short_share = double(std::count_if(piece.begin(), piece.end(), [](double x) { return x <= 3; })) /
                             piece.size();
  rep.pieces.median_stretch = quantileOf(stretch, 0.5);
  rep.pieces.p90_stretch = quantileOf(stretch, 0.9);
  rep.pieces.repeated_share = samples > 0 ? double(repeated) / samples : 0.0;

  const auto clean = [](std::vector<double> v) {
    v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
    return v;
  };
  rep.spreads.push_back(spreadOf("width", "px (rib)", lw, qw));
  rep.spreads.push_back(spreadOf("curvature", "deg/100px", lk, qk));
  rep.spreads.push_back(spreadOf("length", "px", llen, qlen));
  rep.spreads.push_back(spreadOf("total turning", "deg", lturn, qturn));
  rep.spreads.push_back(spreadOf("end taper", "w(10%)/w(mid)", clean(ltaper), clean(qtaper)));

  // Suggestions: each side of each range the queries leave by >= 10% of their samples.
  const double medLen = quantileOf(llen, 0.5), medW = quantileOf(lw, 0.5);
  const auto below = [](const std::vector<double>& v, double t) {
    std::vector<double> o;
    for (double x : v)
      if (x < t) o.push_back(x);
    return o;
  };
  const auto above = [](const std::vector<double>& v, double t) {
    std::vector<double> o;
    for (double x : v)
      if (x > t) o.push_back(x);
    return o;
  };
  const Spread& sw = rep.spreads[0];
  const Spread& sk = rep.spreads[1];
  const Spread& sl = rep.spreads[2];
  const Spread& st = rep.spreads[4];
  if (sw.below >= 0.1) {
    Suggestion s;
    s.width = quantileOf(below(qw, sw.lib_lo), 0.5) * fraction;
    s.length = std::clamp(quantileOf(qlen, 0.5), 6 * s.width, 3 * medLen);
    s.turning_deg = std::clamp(quantileOf(qturn, 0.5), 0.0, 180.0);
    s.why = "queries thinner than every exemplar (" + std::to_string(int(std::lround(100 * sw.below))) +
            "% of query samples under " + std::to_string(int(std::lround(sw.lib_lo))) + " px)";
    s.query_share = sw.below;
    s.library_share = 0.02;
    rep.suggestions.push_back(s);
  }
  if (sw.above >= 0.1) {
    Suggestion s;
    s.width = quantileOf(above(qw, sw.lib_hi), 0.5) * fraction;
    s.length = std::max(4 * s.width, quantileOf(qlen, 0.5));
    s.why = "queries wider than every exemplar (" + std::to_string(int(std::lround(100 * sw.above))) +
            "% over " + std::to_string(int(std::lround(sw.lib_hi))) + " px)";
    s.query_share = sw.above;
    s.library_share = 0.02;
    rep.suggestions.push_back(s);
  }
  if (sk.above >= 0.1) {
    Suggestion s;
    const double k = quantileOf(above(qk, sk.lib_hi), 0.5);  // deg per 100 px
    s.width = medW * fraction;
    s.length = std::clamp(quantileOf(qlen, 0.5), 3 * s.width, medLen);
    s.turning_deg = std::clamp(k * s.length / 100.0, 45.0, 300.0);
    s.why = "queries curve more tightly than any exemplar (" + std::to_string(int(std::lround(100 * sk.above))) +
            "% of query samples over " + std::to_string(int(std::lround(sk.lib_hi))) + " deg/100px)";
    s.query_share = sk.above;
    s.library_share = 0.02;
    rep.suggestions.push_back(s);
  }
  if (sl.below >= 0.1) {
    Suggestion s;
    s.width = medW * fraction;
    s.length = std::max(s.width, quantileOf(below(qlen, sl.lib_lo), 0.5));
    s.dab = s.length < 2.5 * s.width;
    s.why = "queries shorter than every exemplar (" + std::to_string(int(std::lround(100 * sl.below))) +
            "% of strokes under " + std::to_string(int(std::lround(sl.lib_lo))) + " px)" +
            (s.dab ? ": dabs and taps" : "");
    s.query_share = sl.below;
    s.library_share = 0.02;
    rep.suggestions.push_back(s);
  }
  if (sl.above >= 0.1) {
    Suggestion s;
    s.width = medW * fraction;
    s.length = quantileOf(above(qlen, sl.lib_hi), 0.5);
    s.turning_deg = std::clamp(quantileOf(qturn, 0.75), 0.0, 270.0);
    s.why = "queries longer than every exemplar (" + std::to_string(int(std::lround(100 * sl.above))) +
            "% of strokes over " + std::to_string(int(std::lround(sl.lib_hi))) + " px)";
    s.query_share = sl.above;
    s.library_share = 0.02;
    rep.suggestions.push_back(s);
  }
  if (st.outside >= 0.2) {
    Suggestion s;
    s.width = medW * fraction;
    s.length = std::clamp(quantileOf(qlen, 0.5), 4 * s.width, 3 * medLen);
    s.why = "query ends taper unlike the exemplars' (" + std::to_string(int(std::lround(100 * st.outside))) +
            "% of strokes outside their end-taper range): strokes with a pressure ramp in and out";
    s.query_share = st.outside;
    s.library_share = 0.02;
    rep.suggestions.push_back(s);
  }
  if (rep.pieces.repeated_share > 0.1 || rep.pieces.median_piece < 4) {
    Suggestion s;
    s.width = medW * fraction;
    s.length = std::clamp(quantileOf(qlen, 0.75), 4 * s.width, 3 * medLen);
    s.turning_deg = std::clamp(quantileOf(qturn, 0.5), 0.0, 180.0);
    s.why = "the DP builds strokes from short or repeated pieces (median piece " +
            std::to_string(int(std::lround(rep.pieces.median_piece))) + " samples, " +
            std::to_string(int(std::lround(100 * rep.pieces.repeated_share))) +
            "% of samples repeat a range): more long strokes like the queries";
    s.query_share = rep.pieces.repeated_share;
    rep.suggestions.push_back(s);
  }
  std::stable_sort(rep.suggestions.begin(), rep.suggestions.end(),
                   [](const Suggestion& a, const Suggestion& b) { return a.query_share > b.query_share; });
  return rep;
}

cv::Mat coveragePlot(const CoverageReport& r, int size) {
  const int pad = 50;
  cv::Mat img(size + 2 * pad, size + 2 * pad, CV_8UC3, cv::Scalar(255, 255, 255));
  float wmax = 1, kmax = 1;
  for (const auto& p : r.lib_points) wmax = std::max(wmax, p.first), kmax = std::max(kmax, p.second);
  for (const auto& p : r.query_points) wmax = std::max(wmax, p.first), kmax = std::max(kmax, p.second);
  // Log curvature axis: 0.1 .. kmax deg/100px.
  const double k0 = 0.1, lk = std::log10(std::max(1.0, double(kmax)) / k0);
  const auto at = [&](float w, float k) {
    const double x = pad + size * (w / (wmax * 1.05));
    const double y = pad + size - size * std::log10(std::max(double(k), k0) / k0) / std::max(1e-6, lk);
    return cv::Point(static_cast<int>(x), static_cast<int>(y));
  };
  cv::rectangle(img, {pad, pad}, {pad + size, pad + size}, cv::Scalar(0, 0, 0));
  for (const auto& p : r.query_points) cv::circle(img, at(p.first, p.second), 2, cv::Scalar(90, 90, 230), cv::FILLED);
  for (const auto& p : r.lib_points) cv::circle(img, at(p.first, p.second), 2, cv::Scalar(60, 60, 60), cv::FILLED);
  const auto text = [&](const std::string& s, cv::Point o, double sc = 0.45) {
    cv::putText(img, s, o, cv::FONT_HERSHEY_SIMPLEX, sc, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };
  text(r.medium + ": library samples (dark) vs pen-path queries (red)", {pad, 30}, 0.5);
  text("width (rib, px)  0 .. " + std::to_string(int(wmax * 1.05)), {pad, pad + size + 30});
  text("|curvature| deg/100px, log: 0.1 .. " + std::to_string(int(kmax)), {4, pad - 6});
  return img;
}

void drawSuggestion(cv::Mat& sheet, const cv::Rect& cell, const Suggestion& s, int number) {
  // A polyline: an arc of turning_deg (a dab: a short straight tick), fitted into the cell.
  const int n = 60;
  rt::Polyline p;
  const double turn = s.dab ? 0.0 : s.turning_deg * CV_PI / 180.0;
  const double len = std::max(1.0, s.length);
  for (int i = 0; i < n; ++i) {
    const double t = double(i) / (n - 1);
    if (std::abs(turn) < 1e-3) {
      p.emplace_back(static_cast<float>(t * len), 0.f);
    } else {
      const double R = len / turn;
      p.emplace_back(static_cast<float>(R * std::sin(t * turn)), static_cast<float>(R * (1 - std::cos(t * turn))));
    }
  }
  cv::Rect2f bb = cv::boundingRect(p);
  const double w = std::max(1.0, s.width);
  const double bw = bb.width + w, bh = bb.height + w;
  const double inner_w = cell.width * 0.8, inner_h = cell.height * 0.6;
  const double sc = std::min(inner_w / bw, inner_h / bh);
  std::vector<cv::Point> pts;
  for (const auto& q : p)
    pts.emplace_back(static_cast<int>(cell.x + cell.width * 0.5 + (q.x - bb.x - bb.width * 0.5) * sc),
                     static_cast<int>(cell.y + cell.height * 0.45 + (q.y - bb.y - bb.height * 0.5) * sc));
  cv::Mat layer = sheet.clone();
  cv::polylines(layer, pts, false, cv::Scalar(150, 150, 150), std::max(1, static_cast<int>(w * sc)), cv::LINE_AA);
  cv::addWeighted(layer, 0.35, sheet, 0.65, 0, sheet);  // faint: a guide to paint over
  std::ostringstream label;
  label << "#" << number << (s.dab ? " dab" : "") << " w~" << int(std::lround(s.width)) << "px L~"
        << int(std::lround(s.length)) << "px";
  if (!s.dab && s.turning_deg > 1) label << " arc " << int(std::lround(s.turning_deg)) << "deg";
  const double fs = std::max(0.3, cell.width / 700.0);
  cv::putText(sheet, label.str(), {cell.x + 6, cell.y + cell.height - 10}, cv::FONT_HERSHEY_SIMPLEX, fs,
              cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
}

}  // namespace realbrush::eval
