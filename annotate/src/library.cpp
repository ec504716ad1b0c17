// Extraction over a whole library: one transaction per exemplar, failures recorded.
#include <chrono>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "internal.hpp"
#include "realbrush/runtime/color.hpp"
#include "realbrush/runtime/exemplar_data.hpp"

namespace realbrush::annotate {

namespace detail {
cv::Mat asDarkOnLight(const db::Library& lib, std::int64_t capture_id) {
  cv::Mat photo = lib.decodeCapture(capture_id);
  // rb-capture import records the polarity (declared with --polarity, or detected).
  std::string polarity;
  try {
    const nlohmann::json meta = nlohmann::json::parse(lib.capture(capture_id, false).metadata_json);
    if (meta.is_object() && meta.contains("polarity") && meta["polarity"].is_string()) polarity = meta["polarity"];
  } catch (const nlohmann::json::exception&) {
    // Metadata that is not json says nothing about polarity: the photo is taken as it is.
  }
  if (polarity == "light-on-dark") {
    // Paint lighter than its ground: inverted, the ground is the paper white that extraction
    // flat-fields to and the paint's lightness falls with its density, as on paper.
    if (photo.channels() == 4) cv::cvtColor(photo, photo, cv::COLOR_BGRA2BGR);
    cv::Mat inv;
    if (photo.depth() == CV_8U) cv::bitwise_not(photo, inv);
    else if (photo.depth() == CV_16U) cv::subtract(cv::Scalar::all(65535), photo, inv);
    else inv = photo;
    photo = inv;
  }
  return photo;
}

// Full colour (issue 14): the stroke's chroma relative to its dominant pigment, over the
// shape record's crop and domain, from the same flat field extraction measured lightness on
// (flatField over the annotation's region, so the paper white is the one L* was divided by).
db::Derived chromaRecord(const cv::Mat& photo, const db::Annotation& a, const ShapeResult& r, const ExtractParams& p) {
  const cv::Mat bgr = toBgr8(photo);
  const cv::Rect region = regionIn(bgr, a.region);
  const cv::Mat colour = flatField(bgr, region, p);
  const cv::Rect crop = r.crop - region.tl();
  cv::Mat lab;
  cv::cvtColor(colour(crop), lab, cv::COLOR_BGR2Lab);
  const cv::Mat& domain = r.stroke.domain;
  if (domain.size() != crop.size()) throw ExtractError("chroma: the mask is not the crop's size");
  runtime::ChromaOffsets c;
  try {
    c = runtime::measureChroma(lab, domain);
  } catch (const std::invalid_argument& e) {
    throw ExtractError(std::string("chroma: ") + e.what());
  }
  return {runtime::derived::kChroma, runtime::derived::encodeChroma(c.offset), runtime::derived::chromaJson(c)};
}

}  // namespace detail

ExtractionReport extractLibrary(db::Library& lib, const ExemplarFilter& filter, const Progress& progress,
                                const ExtractParams& p) {
  return extractLibrary(lib, filter, progress, p, ResultSink());
}

ExtractionReport extractLibrary(db::Library& lib, const ExemplarFilter& filter, const Progress& progress,
                                const ExtractParams& p, const ResultSink& sink) {
  std::vector<db::Medium> media;
  if (filter.medium) {
    auto m = lib.findMedium(*filter.medium);
    if (!m) throw ExtractError(lib.file().string() + ": no medium named '" + *filter.medium + "'");
    media.push_back(*m);
  } else {
    media = lib.media();
  }
  struct Job { db::Medium medium; db::Exemplar ex; };
  std::vector<Job> jobs;
  for (const auto& m : media)
    for (auto& e : lib.exemplars(m.id))
      if (!filter.exemplar || e.name == *filter.exemplar) jobs.push_back({m, std::move(e)});
  if (filter.exemplar && jobs.empty())
    throw ExtractError(lib.file().string() + ": no exemplar named '" + *filter.exemplar + "'" +
                       (filter.medium ? " in medium '" + *filter.medium + "'" : std::string()));

  ExtractionReport report;
  int done = 0;
  for (const auto& job : jobs) {
    const auto t0 = std::chrono::steady_clock::now();
    ExemplarOutcome out;
    out.id = job.ex.id;
    out.medium = job.medium.name;
    out.name = job.ex.name;
    out.role = job.ex.role;
    try {
      const cv::Mat photo = detail::asDarkOnLight(lib, job.ex.capture_id);
      std::vector<db::Derived> items;
      if (job.ex.role == db::Role::Shape) {
        const ShapeResult r = extractShape(photo, job.ex.annotation, p);
        items = r.toDerived();
        items.push_back(detail::chromaRecord(photo, job.ex.annotation, r, p));
        out.suspect = r.suspectReason();
        if (sink) sink(job.ex, &r, nullptr);
      } else {
        cv::Mat before;
        if (job.ex.annotation.before_capture_id) before = detail::asDarkOnLight(lib, *job.ex.annotation.before_capture_id);
        const PairResult r = extractPair(photo, before, job.ex.annotation, job.ex.role, p);
        items = r.toDerived();
        out.suspect = r.suspectReason();
        if (sink) sink(job.ex, nullptr, &r);
      }
      lib.replaceDerived(job.ex.id, items, out.suspect.empty() ? db::ExemplarState::Extracted : db::ExemplarState::Suspect,
                         out.suspect);
      out.extracted = true;
      ++report.extracted;
      if (!out.suspect.empty()) ++report.suspect;
    } catch (const ExtractError& e) {
      out.reason = e.what();
    } catch (const runtime::GeometryError& e) {
      out.reason = e.what();
    } catch (const cv::Exception& e) {
      out.reason = std::string("image processing failed: ") + e.what();
    } catch (const db::Error& e) {
      out.reason = e.what();
    }
    if (!out.extracted) {
      lib.markFailed(job.ex.id, out.reason);
      ++report.failed;
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    report.outcomes.push_back(out);
    ++done;
    if (progress) progress(done, static_cast<int>(jobs.size()), out);
  }
  return report;
}

}  // namespace realbrush::annotate
