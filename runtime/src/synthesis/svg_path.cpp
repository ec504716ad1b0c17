#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

#include "realbrush/runtime/script.hpp"

namespace realbrush::runtime {

namespace {

class PathLexer {
 public:
  explicit PathLexer(const std::string& d) : d_(d) {}

  void skipSeparators() {
    while (pos_ < d_.size() && (std::isspace(static_cast<unsigned char>(d_[pos_])) || d_[pos_] == ','))
      ++pos_;
  }
  bool atEnd() {
    skipSeparators();
    return pos_ >= d_.size();
  }
  bool nextIsCommand() {
    skipSeparators();
    return pos_ < d_.size() && std::isalpha(static_cast<unsigned char>(d_[pos_])) &&
           d_[pos_] != 'e' && d_[pos_] != 'E';
  }
  char command() { return d_[pos_++]; }
  bool nextIsNumber() {
    skipSeparators();
    if (pos_ >= d_.size()) return false;
    const char c = d_[pos_];
    return std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.';
  }
  double number(char cmd) {
    skipSeparators();
    const char* begin = d_.data() + pos_;
    const char* end = d_.data() + d_.size();
    if (begin < end && *begin == '+') ++begin;
    double v = 0;
    auto [ptr, ec] = std::from_chars(begin, end, v);
    if (ec != std::errc() || ptr == begin) {
      throw ScriptError("svg path: command '" + std::string(1, cmd) + "' at offset " +
                        std::to_string(pos_) + " expects a number");
    }
    if (!std::isfinite(v)) {
      throw ScriptError("svg path: non-finite number at offset " + std::to_string(pos_));
    }
    pos_ = static_cast<std::size_t>(ptr - d_.data());
    return v;
  }
  std::size_t pos() const { return pos_; }

 private:
  const std::string& d_;
  std::size_t pos_ = 0;
};

cv::Point2d lerp(cv::Point2d a, cv::Point2d b, double t) { return a + (b - a) * t; }

int subdivisions(double control_length, double max_chord) {
  return std::clamp(static_cast<int>(std::ceil(control_length / max_chord)), 1, 4096);
}

}  // namespace

std::vector<Polyline> parseSvgPath(const std::string& d, double max_chord, const SvgLimits& limits) {
  if (d.size() > 10'000'000) throw ScriptError("svg path: longer than 10 MB");
  PathLexer lex(d);
  std::vector<Polyline> out;
  Polyline current;
  cv::Point2d pen(0, 0), start(0, 0), last_control(0, 0);
  char prev_cmd = 0;
  std::size_t emitted = 0;
  const auto emit = [&](cv::Point2d p) {
    if (++emitted > limits.max_points)
      throw ScriptError("svg path: more than " + std::to_string(limits.max_points) +
                        " points once curves are flattened (the limit per stroke)");
    current.emplace_back(float(p.x), float(p.y));
  };
  // Every end and control point is checked before a curve through it is flattened: a control
  // point at 1e9 would otherwise make a curve of a billion pixels.
  const auto inside = [&](cv::Point2d p, char c, std::size_t at) {
    if (p.x < limits.min_x || p.x > limits.max_x || p.y < limits.min_y || p.y > limits.max_y) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "(%g, %g)", p.x, p.y);
      char box[160];
      std::snprintf(box, sizeof box, "x %g..%g, y %g..%g", limits.min_x, limits.max_x, limits.min_y, limits.max_y);
      throw ScriptError("svg path: point " + std::string(buf) + " of command '" + std::string(1, c) + "' at offset " +
                        std::to_string(at) + " lies outside " + limits.area + " (" + box + ")");
    }
    return p;
  };
  const auto finish = [&] {
    if (current.size() >= 1) out.push_back(current);
    current.clear();
  };
  if (!lex.nextIsCommand()) {
    if (lex.atEnd()) return out;
    throw ScriptError("svg path: must start with a command (M)");
  }
  char cmd = 0;
  while (!lex.atEnd()) {
    if (lex.nextIsCommand()) {
      cmd = lex.command();
    } else if (cmd == 0) {
      throw ScriptError("svg path: number before any command");
    } else if (cmd == 'Z' || cmd == 'z') {
      throw ScriptError("svg path: number after 'Z' at offset " + std::to_string(lex.pos()));
    } else if (cmd == 'M') {
      cmd = 'L';  // implicit lineto after moveto
    } else if (cmd == 'm') {
      cmd = 'l';
    }
    const bool rel = std::islower(static_cast<unsigned char>(cmd));
    const char up = static_cast<char>(std::toupper(static_cast<unsigned char>(cmd)));
    if (prev_cmd == 0 && up != 'M') throw ScriptError("svg path: must start with a moveto (M or m)");
    const cv::Point2d base = rel ? pen : cv::Point2d(0, 0);
    const auto point = [&] {
      const std::size_t at = lex.pos();
      const double x = lex.number(cmd);
      const double y = lex.number(cmd);
      return inside(base + cv::Point2d(x, y), cmd, at);
    };
    if (up != 'Z' && !lex.nextIsNumber()) {
      throw ScriptError("svg path: command '" + std::string(1, cmd) + "' at offset " +
                        std::to_string(lex.pos()) + " has no coordinates");
    }
    switch (up) {
      case 'M': {
        finish();
        pen = start = point();
        emit(pen);
        break;
      }
      case 'L': pen = point(); emit(pen); break;
      case 'H': {
        const double x = lex.number(cmd);
        pen.x = rel ? pen.x + x : x;
        inside(pen, cmd, lex.pos());
        emit(pen);
        break;
      }
      case 'V': {
        const double y = lex.number(cmd);
        pen.y = rel ? pen.y + y : y;
        inside(pen, cmd, lex.pos());
        emit(pen);
        break;
      }
      case 'C':
      case 'S': {
        cv::Point2d c1;
        if (up == 'S') {
          const char pu = static_cast<char>(std::toupper(static_cast<unsigned char>(prev_cmd)));
          c1 = inside((pu == 'C' || pu == 'S') ? pen * 2 - last_control : pen, cmd, lex.pos());
        } else {
          c1 = point();
        }
        const cv::Point2d c2 = point(), p3 = point();
        const double len = cv::norm(c1 - pen) + cv::norm(c2 - c1) + cv::norm(p3 - c2);
        const int n = subdivisions(len, max_chord);
        for (int i = 1; i <= n; ++i) {
          const double t = double(i) / n;
          const cv::Point2d a = lerp(pen, c1, t), b = lerp(c1, c2, t), c = lerp(c2, p3, t);
          emit(lerp(lerp(a, b, t), lerp(b, c, t), t));
        }
        last_control = c2;
        pen = p3;
        break;
      }
      case 'Q':
      case 'T': {
        cv::Point2d c1;
        if (up == 'T') {
          const char pu = static_cast<char>(std::toupper(static_cast<unsigned char>(prev_cmd)));
          c1 = inside((pu == 'Q' || pu == 'T') ? pen * 2 - last_control : pen, cmd, lex.pos());
        } else {
          c1 = point();
        }
        const cv::Point2d p2 = point();
        const int n = subdivisions(cv::norm(c1 - pen) + cv::norm(p2 - c1), max_chord);
        for (int i = 1; i <= n; ++i) {
          const double t = double(i) / n;
          emit(lerp(lerp(pen, c1, t), lerp(c1, p2, t), t));
        }
        last_control = c1;
        pen = p2;
        break;
      }
      case 'Z':
        pen = start;
        emit(pen);
        break;
      case 'A':
        throw ScriptError("svg path: arc command '" + std::string(1, cmd) +
                          "' is not supported; convert arcs to curves");
      default:
        throw ScriptError("svg path: unknown command '" + std::string(1, cmd) + "' at offset " +
                          std::to_string(lex.pos() - 1));
    }
    prev_cmd = cmd;
  }
  finish();
  return out;
}

}  // namespace realbrush::runtime
