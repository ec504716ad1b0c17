// The capture sheet: rendering (PNG, PDF), marker detection (OpenCV 4.6 contrib aruco API),
// sheet outline detection and rectification.
#include "realbrush/capture/sheet.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace realbrush::capture {

cv::Point2d SheetLayout::markerOrigin(int i) const {
  const double right = width_mm - margin_mm - marker_mm, bottom = height_mm - margin_mm - marker_mm;
  switch (i) {
    case 0: return {margin_mm, margin_mm};
    case 1: return {right, margin_mm};
    case 2: return {right, bottom};
    default: return {margin_mm, bottom};
  }
}

cv::Rect2d SheetLayout::gridRect() const {
  const double top = margin_mm + marker_mm + grid_gap_mm;
  return {margin_mm, top, width_mm - 2 * margin_mm, height_mm - 2 * top};
}

cv::Rect2d SheetLayout::cell(int k) const {
  const cv::Rect2d g = gridRect();
  const double w = g.width / grid_cols, h = g.height / grid_rows;
  return {g.x + (k % grid_cols) * w, g.y + (k / grid_cols) * h, w, h};
}

namespace {

cv::Ptr<cv::aruco::Dictionary> sheetDictionary() {
  return cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
}

cv::Mat toGray8(const cv::Mat& photo) {
  cv::Mat g = photo;
  if (g.channels() == 3) cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  else if (g.channels() == 4) cv::cvtColor(g, g, cv::COLOR_BGRA2GRAY);
  if (g.depth() == CV_16U) g.convertTo(g, CV_8U, 1.0 / 257.0);
  else if (g.depth() == CV_32F) g.convertTo(g, CV_8U, 255.0);
  return g;
}

// Rename over the target only once the whole file is written.
void writeAtomically(const std::string& path, const std::vector<unsigned char>& bytes) {
  const std::string tmp = path + ".tmp";
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw std::runtime_error(path + ": cannot write");
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      out.flush();
      if (!out) throw std::runtime_error(path + ": write failed (disk full?)");
    }
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);  // no empty .tmp left behind on a full disk
    throw;
  }
}

// One page, one image XObject; JPEG bytes go in as-is (DCTDecode), so no compressor is needed.
std::vector<unsigned char> pdfWithJpeg(const std::vector<unsigned char>& jpeg, int w_px, int h_px,
                                       double w_pt, double h_pt) {
  std::ostringstream pdf;
  std::vector<std::size_t> offsets;
  pdf << "%PDF-1.4\n%\xE2\xE3\xCF\xD3\n";
  auto obj = [&](const std::string& body) {
    offsets.push_back(static_cast<std::size_t>(pdf.tellp()));
    pdf << offsets.size() << " 0 obj\n" << body << "\nendobj\n";
  };
  std::ostringstream content;
  content << "q " << w_pt << " 0 0 " << h_pt << " 0 0 cm /Im0 Do Q";
  obj("<< /Type /Catalog /Pages 2 0 R >>");
  obj("<< /Type /Pages /Kids [3 0 R] /Count 1 >>");
  {
    std::ostringstream s;
    s << "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " << w_pt << " " << h_pt
      << "] /Resources << /XObject << /Im0 4 0 R >> >> /Contents 5 0 R >>";
    obj(s.str());
  }
  {
    offsets.push_back(static_cast<std::size_t>(pdf.tellp()));
    pdf << offsets.size() << " 0 obj\n<< /Type /XObject /Subtype /Image /Width " << w_px << " /Height " << h_px
        << " /ColorSpace /DeviceGray /BitsPerComponent 8 /Filter /DCTDecode /Length " << jpeg.size() << " >>\nstream\n";
    pdf.write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
    pdf << "\nendstream\nendobj\n";
  }
  {
    const std::string c = content.str();
    std::ostringstream s;
    s << "<< /Length " << c.size() << " >>\nstream\n" << c << "\nendstream";
    obj(s.str());
  }
  const auto xref = static_cast<std::size_t>(pdf.tellp());
  pdf << "xref\n0 " << offsets.size() + 1 << "\n0000000000 65535 f \n";
  for (auto off : offsets) {
    char line[24];
    std::snprintf(line, sizeof line, "%010zu 00000 n \n", off);
    pdf << line;
  }
  pdf << "trailer\n<< /Size " << offsets.size() + 1 << " /Root 1 0 R >>\nstartxref\n" << xref << "\n%%EOF\n";
  const std::string s = pdf.str();
  return {s.begin(), s.end()};
}

}  // namespace

cv::Mat renderMarkerSheet(const SheetLayout& L, double ppm) {
  const cv::Size size(static_cast<int>(std::lround(L.width_mm * ppm)), static_cast<int>(std::lround(L.height_mm * ppm)));
  cv::Mat sheet(size, CV_8UC3, cv::Scalar::all(255));
  auto px = [&](double mm) { return static_cast<int>(std::lround(mm * ppm)); };
  const int side = px(L.marker_mm);
  for (int i = 0; i < 4; ++i) {
    cv::Mat m;
    cv::aruco::drawMarker(sheetDictionary(), L.marker_ids[i], side, m, 1);
    cv::cvtColor(m, m, cv::COLOR_GRAY2BGR);
    const cv::Point2d o = L.markerOrigin(i);
    m.copyTo(sheet(cv::Rect(px(o.x), px(o.y), side, side)));
  }
  const int line = std::max(1, px(L.line_mm));
  const cv::Scalar grey(110, 110, 110);
  const double font_scale = (L.number_mm * ppm) / 22.0;  // Hershey simplex digits are ~22 units tall at scale 1
  const int font_thick = std::max(1, px(0.35));
  for (int k = 0; k < L.cells(); ++k) {
    const cv::Rect2d c = L.cell(k);
    cv::rectangle(sheet, cv::Point(px(c.x), px(c.y)), cv::Point(px(c.x + c.width), px(c.y + c.height)), grey, line);
    cv::putText(sheet, std::to_string(k + 1), cv::Point(px(c.x + 2), px(c.y + 2 + L.number_mm)),
                cv::FONT_HERSHEY_SIMPLEX, font_scale, grey, font_thick, cv::LINE_AA);
  }
  std::ostringstream caption;
  caption << "RealBrush capture sheet v" << L.version << "  markers " << L.marker_mm << " mm  print at 100%";
  const cv::Point2d bl = L.markerOrigin(3);
  cv::putText(sheet, caption.str(), cv::Point(px(bl.x + L.marker_mm + 5), px(bl.y + L.marker_mm - 1)),
              cv::FONT_HERSHEY_SIMPLEX, (2.5 * ppm) / 22.0, grey, std::max(1, px(0.25)), cv::LINE_AA);
  return sheet;
}

void writeMarkerSheet(const SheetLayout& layout, const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".pdf") {
    const double ppm = 300.0 / 25.4;
    cv::Mat gray = toGray8(renderMarkerSheet(layout, ppm));
    std::vector<unsigned char> jpeg;
    cv::imencode(".jpg", gray, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95});
    const double pt_per_mm = 72.0 / 25.4;
    writeAtomically(path, pdfWithJpeg(jpeg, gray.cols, gray.rows, layout.width_mm * pt_per_mm, layout.height_mm * pt_per_mm));
  } else if (ext == ".png") {
    std::vector<unsigned char> png;
    cv::imencode(".png", renderMarkerSheet(layout, 300.0 / 25.4), png);
    writeAtomically(path, png);
  } else {
    throw std::runtime_error(path + ": unknown sheet format '" + ext + "' (use .png or .pdf)");
  }
}

std::optional<SheetDetection> detectMarkerSheet(const cv::Mat& photo, const SheetLayout& L, double ppm) {
  const cv::Mat gray = toGray8(photo);
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners, rejected;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, sheetDictionary(), corners, ids, params, rejected);

  SheetDetection d;
  std::vector<cv::Point2f> src, dst;
  double side_sum = 0;
  for (std::size_t j = 0; j < ids.size(); ++j) {
    const int* it = std::find(std::begin(L.marker_ids), std::end(L.marker_ids), ids[j]);
    if (it == std::end(L.marker_ids)) continue;
    const int i = static_cast<int>(it - std::begin(L.marker_ids));
    if (std::find(d.marker_ids.begin(), d.marker_ids.end(), i) != d.marker_ids.end()) continue;  // seen twice: keep first
    d.marker_ids.push_back(i);
    const cv::Point2d o = L.markerOrigin(i);
    const double s = L.marker_mm;
    const cv::Point2d sheet_mm[4] = {o, o + cv::Point2d(s, 0), o + cv::Point2d(s, s), o + cv::Point2d(0, s)};
    for (int c = 0; c < 4; ++c) {
      src.push_back(corners[j][static_cast<std::size_t>(c)]);
      dst.emplace_back(static_cast<float>(sheet_mm[c].x * ppm), static_cast<float>(sheet_mm[c].y * ppm));
      side_sum += cv::norm(corners[j][static_cast<std::size_t>(c)] - corners[j][static_cast<std::size_t>((c + 1) % 4)]);
    }
  }
  if (d.marker_ids.size() < 3) return std::nullopt;
  const cv::Mat H = cv::findHomography(src, dst, 0);
  if (H.empty()) return std::nullopt;
  d.homography = cv::Matx33d(H);
  d.rectified_size = cv::Size(static_cast<int>(std::lround(L.width_mm * ppm)), static_cast<int>(std::lround(L.height_mm * ppm)));
  d.px_per_mm = ppm;
  d.photo_px_per_mm = side_sum / static_cast<double>(src.size()) / L.marker_mm;
  std::vector<cv::Point2f> proj;
  cv::perspectiveTransform(src, proj, H);
  double se = 0;
  for (std::size_t k = 0; k < proj.size(); ++k) se += std::pow(cv::norm(proj[k] - dst[k]), 2);
  d.reprojection_rms_px = std::sqrt(se / static_cast<double>(proj.size()));
  return d;
}

std::optional<std::array<cv::Point2f, 4>> findSheetCorners(const cv::Mat& photo) {
  cv::Mat g = toGray8(photo), bw;
  cv::GaussianBlur(g, g, cv::Size(5, 5), 0);
  cv::threshold(g, bw, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(bw, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  double best_area = 0.1 * g.total();  // the sheet fills a good part of the frame
  std::optional<std::array<cv::Point2f, 4>> best;
  for (auto& c : contours) {
    const double area = cv::contourArea(c);
    if (area < best_area) continue;
    std::vector<cv::Point> poly;
    cv::approxPolyDP(c, poly, 0.02 * cv::arcLength(c, true), true);
    if (poly.size() != 4 || !cv::isContourConvex(poly)) continue;
    std::array<cv::Point2f, 4> q;
    // Top-left has the smallest x+y, bottom-right the largest; top-right the smallest y-x.
    auto by = [&](auto key) {
      return *std::min_element(poly.begin(), poly.end(), [&](auto a, auto b) { return key(a) < key(b); });
    };
    q[0] = by([](cv::Point p) { return p.x + p.y; });
    q[2] = by([](cv::Point p) { return -(p.x + p.y); });
    q[1] = by([](cv::Point p) { return p.y - p.x; });
    q[3] = by([](cv::Point p) { return p.x - p.y; });
    std::vector<cv::Point2f> refine(q.begin(), q.end());
    cv::cornerSubPix(g, refine, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    std::copy(refine.begin(), refine.end(), q.begin());
    best_area = area;
    best = q;
  }
  return best;
}

SheetDetection sheetFromCorners(const std::array<cv::Point2f, 4>& corners, const SheetLayout& L, double ppm) {
  const float w = static_cast<float>(L.width_mm * ppm), h = static_cast<float>(L.height_mm * ppm);
  const cv::Point2f dst[4] = {{0, 0}, {w, 0}, {w, h}, {0, h}};
  SheetDetection d;
  d.homography = cv::Matx33d(cv::getPerspectiveTransform(corners.data(), dst));
  d.rectified_size = cv::Size(static_cast<int>(std::lround(w)), static_cast<int>(std::lround(h)));
  d.px_per_mm = ppm;
  const double top = cv::norm(corners[1] - corners[0]), bottom = cv::norm(corners[2] - corners[3]);
  d.photo_px_per_mm = (top + bottom) / 2 / L.width_mm;
  return d;
}

cv::Mat rectify(const cv::Mat& photo, const cv::Matx33d& H, cv::Size size) {
  cv::Mat out;
  cv::warpPerspective(photo, out, cv::Mat(H), size, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

}  // namespace realbrush::capture
