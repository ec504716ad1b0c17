// Pictures of what extraction derived, for people to check (rb-annotate show, the studio).
#pragma once

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "realbrush/db/library.hpp"

namespace realbrush::annotate {

/// The exemplar's photo crop with spine, samples, ribs, outline, u,v as colour, and for
/// pairs F/B/Ω/Ψ and the eight polylines drawn over it; beside it, the lightness and the
/// operators (smear or smudge, attenuation) and the feature square. 8-bit BGR. Reads only
/// derived records (the exemplar must be extracted); throws db::Error or ExtractError.
cv::Mat renderOverlay(const db::Library& lib, std::int64_t exemplar_id, int scale = 2);

}  // namespace realbrush::annotate
