// The contract between extraction (annotate/, writer) and painting (runtime/, reader):
// which derived records an extracted exemplar has, and how each is encoded.
// All derived images share one frame: the exemplar's crop of the capture, whose origin in
// capture pixels is stored in "crop". Polylines in JSON are in that crop frame too.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/color.hpp"
#include "realbrush/runtime/geometry.hpp"

namespace realbrush::runtime::derived {

// Every role.
inline constexpr const char* kCrop = "crop";                    ///< json {x,y,w,h}, capture px
inline constexpr const char* kLightness = "lightness";          ///< CV_16UC1, L* / 100 * 65535
// Shape exemplars (and the foreground stroke of pairs).
inline constexpr const char* kMask = "mask";                    ///< CV_8UC1 0/255, with margin
inline constexpr const char* kUV = "uv";                        ///< CV_16UC3, see encodeUV
inline constexpr const char* kVectorization = "vectorization";  ///< json, see toJson
// Smear / smudge pairs.
inline constexpr const char* kForegroundMask = "foreground_mask";  ///< F, CV_8UC1
inline constexpr const char* kBackgroundMask = "background_mask";  ///< B, CV_8UC1
inline constexpr const char* kBackgroundUV = "background_uv";      ///< CV_16UC3
inline constexpr const char* kBackgroundVectorization = "background_vectorization";  ///< json
inline constexpr const char* kOverlap = "overlap";              ///< Ω, CV_8UC1
inline constexpr const char* kTrailing = "trailing";            ///< Ψ, CV_8UC1
inline constexpr const char* kInteraction = "interaction";      ///< json, see InteractionGeometry
inline constexpr const char* kSmearOperator = "smear_operator";    ///< CV_16UC1, 0..1 * 65535
inline constexpr const char* kSmudgeOperator = "smudge_operator";  ///< CV_16UC1, 0..1 * 65535
inline constexpr const char* kAttenuation = "attenuation";      ///< CV_16UC1, 0..1 * 65535
inline constexpr const char* kFeature = "feature";              ///< CV_16UC1 50x100: ch1 over ch2
inline constexpr const char* kBeforeAligned = "before_aligned"; ///< CV_16UC1 lightness, optional
/// Smudge pairs with a "before" photo: how the medium's pigment mixes with the paper, judged
/// on the trail's tints. json {"law": "filter" | "cover", "filter_residual", "cover_residual",
/// "tint_pixels"}; "filter" = transparent (glazes), "cover" = opaque.
inline constexpr const char* kPigmentLaw = "pigment_law";
/// Shape exemplars, optional (libraries extracted before have none; they paint L-only):
/// the stroke's chroma relative to its dominant pigment (color.hpp ChromaOffsets). Image
/// CV_16UC3 ((a* offset + 128) * 256, (b* offset + 128) * 256, 65535 valid / 0), the
/// lightness image's size; json {"version":1,"pigment":[a,b],"noise":n}.
inline constexpr const char* kChroma = "chroma";

/// u,v (CV_32FC2, NaN outside) <-> CV_16UC3 (u*65535, (v+1)/2*65535, 65535 valid / 0).
cv::Mat encodeUV(const cv::Mat& uv);
cv::Mat decodeUV(const cv::Mat& encoded);
/// Lightness L* in 0..100 (CV_32FC1) <-> CV_16UC1.
cv::Mat encodeLightness(const cv::Mat& L);
cv::Mat decodeLightness(const cv::Mat& encoded);
/// A 0..1 CV_32FC1 channel <-> CV_16UC1.
cv::Mat encodeUnit(const cv::Mat& x);
cv::Mat decodeUnit(const cv::Mat& encoded);

/// The chroma record (kChroma) <-> ChromaOffsets. decodeChroma validates (type, finite
/// numbers, pigment within +-200, noise 0..50) and throws GeometryError naming what is
/// wrong: the record comes from an untrusted file.
cv::Mat encodeChroma(const cv::Mat& offset);
std::string chromaJson(const ChromaOffsets& c);
ChromaOffsets decodeChroma(const cv::Mat& image, const std::string& json);

/// Vectorization JSON: {"version":1,"samples":[[xx,xy,lx,ly,rx,ry],...],"u":[...]}.
/// fromJson validates (finite numbers, monotone u, 2..10000 samples) and throws
/// GeometryError naming what is wrong: the JSON comes from an untrusted file.
nlohmann::json toJson(const Vectorization& v);
Vectorization vectorizationFromJson(const nlohmann::json& j);

/// The vectorized interaction region of a pair (§4.2, §6.3): key points p1..p7 and the
/// eight polylines bounding Ω (six) and Ψ (two), in the crop frame.
struct InteractionGeometry {
  cv::Point2f p[8];                 ///< p[1]..p[7]; p[0] unused
  /// The eight polylines, in this order: Ω's upstream edge p1-p5, p5-p2 (split at the
  /// spine), Ω's downstream edge p3-p6, p6-p4, Ω's sides p1-p3 (left), p2-p4 (right), then
  /// Ψ's sides p3-p7, p4-p7. Empty trailing polylines when there is no Ψ.
  std::vector<Polyline> polylines;
  double overlap_length = 0;        ///< L(Ω) in u units
  double trailing_length = 0;       ///< L(Ψ) in u units (0 when none)
};
nlohmann::json toJson(const InteractionGeometry& g);
InteractionGeometry interactionFromJson(const nlohmann::json& j);

}  // namespace realbrush::runtime::derived
