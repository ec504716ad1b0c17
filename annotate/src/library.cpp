// Extraction over a whole library: one transaction per exemplar, failures recorded.
#include <chrono>

#include <opencv2/core.hpp>

#include "internal.hpp"

namespace realbrush::annotate {

ExtractionReport extractLibrary(db::Library& lib, const ExemplarFilter& filter, const Progress& progress,
                                const ExtractParams& p) {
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
      const cv::Mat photo = lib.decodeCapture(job.ex.capture_id);
      std::vector<db::Derived> items;
      if (job.ex.role == db::Role::Shape) {
        items = extractShape(photo, job.ex.annotation, p).toDerived();
      } else {
        cv::Mat before;
        if (job.ex.annotation.before_capture_id) before = lib.decodeCapture(*job.ex.annotation.before_capture_id);
        items = extractPair(photo, before, job.ex.annotation, job.ex.role, p).toDerived();
      }
      lib.replaceDerived(job.ex.id, items, db::ExemplarState::Extracted);
      out.extracted = true;
      ++report.extracted;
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
