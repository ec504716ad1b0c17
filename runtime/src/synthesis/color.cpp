#include "realbrush/runtime/color.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace realbrush::runtime {

namespace {
int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}
}  // namespace

Rgb8 parseHexColor(const std::string& text) {
  const auto bad = [&] {
    return std::invalid_argument("colour '" + text + "' is not #rrggbb or #rgb");
  };
  if (text.empty() || text[0] != '#') throw bad();
  const std::string h = text.substr(1);
  std::array<int, 6> d{};
  if (h.size() != 3 && h.size() != 6) throw bad();
  for (std::size_t i = 0; i < h.size(); ++i) {
    d[i] = hexDigit(h[i]);
    if (d[i] < 0) throw bad();
  }
  if (h.size() == 3) {
    return Rgb8(static_cast<uchar>(d[0] * 17), static_cast<uchar>(d[1] * 17),
                static_cast<uchar>(d[2] * 17));
  }
  return Rgb8(static_cast<uchar>(d[0] * 16 + d[1]), static_cast<uchar>(d[2] * 16 + d[3]),
              static_cast<uchar>(d[4] * 16 + d[5]));
}

std::string toHex(Rgb8 rgb) {
  static const char* digits = "0123456789abcdef";
  std::string s = "#";
  for (int i = 0; i < 3; ++i) {
    s += digits[rgb[i] >> 4];
    s += digits[rgb[i] & 15];
  }
  return s;
}

// Float conversions through OpenCV (float input avoids the 8-bit table setup cost).
Lab srgbToLab(Rgb8 rgb) {
  cv::Mat3f in(1, 1, cv::Vec3f(rgb[0] / 255.f, rgb[1] / 255.f, rgb[2] / 255.f));
  cv::Mat3f out;
  cv::cvtColor(in, out, cv::COLOR_RGB2Lab);
  return out(0, 0);
}

Rgb8 labToSrgb(Lab lab) {
  cv::Mat3f in(1, 1, lab);
  cv::Mat3f out;
  cv::cvtColor(in, out, cv::COLOR_Lab2RGB);
  const cv::Vec3f c = out(0, 0);
  return Rgb8(cv::saturate_cast<uchar>(c[0] * 255.f), cv::saturate_cast<uchar>(c[1] * 255.f),
              cv::saturate_cast<uchar>(c[2] * 255.f));
}

Lab foregroundColor(float L, Lab target) {
  const float alpha = std::clamp((100.f - L) / 100.f, 0.f, 1.f);
  return Lab(L, alpha * target[1], alpha * target[2]);
}

}  // namespace realbrush::runtime
