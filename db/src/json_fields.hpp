// JSON text columns: polylines [[x,y],...], 3x3 homographies [9 numbers], free-form objects.
// Read from untrusted files, so every parse validates shape and finiteness.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core/types.hpp>

namespace realbrush::db::detail {

inline constexpr std::size_t kMaxPolylinePoints = 1'000'000;

std::string polylineToJson(const std::vector<cv::Point2f>& pts);
/// Throws Error("<what>: ...") on anything but an array of [x, y] finite number pairs.
std::vector<cv::Point2f> polylineFromJson(const std::string& text, const std::string& what);
std::string matrix9ToJson(const std::array<double, 9>& m);
std::array<double, 9> matrix9FromJson(const std::string& text, const std::string& what);
/// Throws unless text is one JSON object (free-form metadata columns).
void checkJsonObject(const std::string& text, const std::string& what);

}  // namespace realbrush::db::detail
