// Loading a medium's smear and smudge exemplars (§4.2 output) for interaction synthesis.
#include <algorithm>
#include <cmath>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "../synthesis/index_cache.hpp"
#include "interaction_data.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/interaction.hpp"
#include "realbrush/runtime/library_index.hpp"

namespace realbrush::runtime {

namespace detail {

InteractionExemplar prepareInteraction(std::int64_t id, const std::string& name, bool smudge, const Vectorization& fg,
                                       const cv::Mat& fg_uv, const cv::Mat& omega, const cv::Mat& op,
                                       const cv::Mat& attenuation, const cv::Mat& feature,
                                       const derived::InteractionGeometry& geometry, bool has_before) {
  if (fg.samples.size() < 2 || fg.u.size() != fg.samples.size())
    throw GeometryError("foreground vectorization needs at least two samples with u");
  if (fg_uv.type() != CV_32FC2 || omega.type() != CV_8UC1 || op.type() != CV_32FC1 || fg_uv.size() != omega.size() ||
      op.size() != omega.size())
    throw GeometryError("u,v, overlap and operator images differ in size or type");
  if (!attenuation.empty() && (attenuation.type() != CV_32FC1 || attenuation.size() != omega.size()))
    throw GeometryError("attenuation mask differs in size or type from the overlap");
  if (feature.type() != CV_32FC1 || feature.cols < 4 || feature.cols > 1024 || feature.rows != 2 * feature.cols)
    throw GeometryError("feature is not a two-channel square (size x 2 size, 32-bit)");
  for (const cv::Mat* m : {&op, &attenuation, &feature}) {
    if (m->empty()) continue;
    double lo = 0, hi = 0;
    cv::minMaxLoc(*m, &lo, &hi);
    if (!(lo >= -1e-3 && hi <= 1 + 1e-3)) throw GeometryError("operator, attenuation or feature outside 0..1");
  }
  if (const std::string why = validateInteraction(geometry); !why.empty())
    throw GeometryError("interaction geometry " + why);

  InteractionExemplar x;
  x.id = id;
  x.name = name;
  x.smudge = smudge;
  x.has_before = has_before;
  RegionFrame f = frameOf(omega, fg_uv);
  const float l_omega = f.overlapLength();
  if (!(l_omega > 1e-4f)) throw GeometryError("overlap region has no extent along the foreground spine");
  f.trail = static_cast<float>(std::clamp(geometry.trailing_length, 0.0, 1.0));
  x.trailing_ratio = std::clamp(f.trail / l_omega, 0.f, 20.f);
  x.op = canonicalGrid(op, f, fg);
  if (smudge) {
    // Without a stored mask no attenuation: the operator alone.
    x.attenuation = attenuation.empty() ? cv::Mat(kGridT, kGridS, CV_32FC1, cv::Scalar(1.f))
                                        : canonicalGrid(attenuation, f, fg);
  }
  x.feature = feature.clone();
  // Columns run across the spine (left to right): mirroring flips them in both channels.
  cv::flip(feature, x.feature_mirror, 1);
  return x;
}

namespace {

nlohmann::json jsonOf(const db::Library& lib, std::int64_t id, const char* name) {
  const auto d = lib.derived(id, name);
  if (!d || d->json.empty()) throw GeometryError(std::string("no '") + name + "' record");
  try {
    return nlohmann::json::parse(d->json);
  } catch (const nlohmann::json::exception& e) {
    throw GeometryError(std::string("'") + name + "' is not JSON: " + e.what());
  }
}

cv::Mat image(const db::Library& lib, std::int64_t id, const char* name, int type) {
  if (!lib.derived(id, name)) throw GeometryError(std::string("no '") + name + "' record");
  cv::Mat m = lib.derivedImage(id, name);
  if (m.type() != type) throw GeometryError(std::string("'") + name + "' has the wrong pixel type");
  return m;
}

InteractionExemplar loadOne(const db::Library& lib, const db::Exemplar& e) {
  const bool smudge = e.role == db::Role::Smudge;
  const Vectorization fg = derived::vectorizationFromJson(jsonOf(lib, e.id, derived::kVectorization));
  const derived::InteractionGeometry g = derived::interactionFromJson(jsonOf(lib, e.id, derived::kInteraction));
  const cv::Mat uv = derived::decodeUV(image(lib, e.id, derived::kUV, CV_16UC3));
  const cv::Mat omega = image(lib, e.id, derived::kOverlap, CV_8UC1);
  const cv::Mat op =
      derived::decodeUnit(image(lib, e.id, smudge ? derived::kSmudgeOperator : derived::kSmearOperator, CV_16UC1));
  cv::Mat att;
  if (smudge && lib.derived(e.id, derived::kAttenuation))
    att = derived::decodeUnit(image(lib, e.id, derived::kAttenuation, CV_16UC1));
  const cv::Mat feature = derived::decodeUnit(image(lib, e.id, derived::kFeature, CV_16UC1));
  const bool before = lib.derived(e.id, derived::kBeforeAligned).has_value();
  return prepareInteraction(e.id, e.name, smudge, fg, uv, omega > 0, op, att, feature, g, before);
}

}  // namespace
}  // namespace detail

InteractionIndex InteractionIndex::load(const db::Library& library, const std::string& medium) {
  const auto m = library.findMedium(medium);
  if (!m) throw IndexError("unknown medium '" + medium + "' in " + library.file().string());
  auto d = std::make_shared<detail::InteractionData>();
  d->medium = medium;
  for (db::Role role : {db::Role::Smear, db::Role::Smudge}) {
    for (const db::Exemplar& e : library.exemplars(m->id, role, d->skipped)) {  // unreadable rows named there
      const std::string who = "exemplar '" + e.name + "' (id " + std::to_string(e.id) + ")";
      if (e.state != db::ExemplarState::Extracted) {
        d->skipped.push_back(who + ": not extracted");
        continue;
      }
      try {
        // From the index cache where the pair's stored records are unchanged (issue 17).
        d->exemplars.push_back(detail::cachedInteraction(library, e, [&] { return detail::loadOne(library, e); }));
      } catch (const std::exception& ex) {
        d->skipped.push_back(who + ": " + ex.what());
        continue;
      }
      // The mixing law is a vote; a record that says something else is not counted.
      if (const auto law = library.derived(e.id, derived::kPigmentLaw); law && !law->json.empty()) {
        const nlohmann::json j = nlohmann::json::parse(law->json, nullptr, false);
        const std::string v = j.is_object() && j.contains("law") && j["law"].is_string() ? j["law"].get<std::string>() : "";
        if (v == "filter") ++d->filter_votes;
        else if (v == "cover") ++d->cover_votes;
        else d->skipped.push_back(who + ": pigment_law not understood (not counted)");
      }
    }
  }
  return InteractionIndex(std::move(d));
}

InteractionIndex InteractionIndex::fromData(std::shared_ptr<detail::InteractionData> data) {
  return InteractionIndex(std::move(data));
}

std::vector<InteractionIndex::PairSummary> InteractionIndex::pairs() const {
  std::vector<PairSummary> out;
  for (const auto& x : data_->exemplars) out.push_back({x.name, x.smudge, x.trailing_ratio});
  return out;
}

InteractionIndex InteractionIndex::without(const std::string& exemplar_name) const {
  auto d = std::make_shared<detail::InteractionData>(*data_);
  const auto n = std::erase_if(d->exemplars, [&](const detail::InteractionExemplar& x) { return x.name == exemplar_name; });
  if (n == 0) throw IndexError("medium '" + data_->medium + "' has no smear or smudge pair '" + exemplar_name + "'");
  return InteractionIndex(std::move(d));
}

InteractionIndex InteractionIndex::empty(const std::string& medium) {
  auto d = std::make_shared<detail::InteractionData>();
  d->medium = medium;
  return InteractionIndex(std::move(d));
}

const std::string& InteractionIndex::medium() const { return data_->medium; }
int InteractionIndex::smearCount() const {
  return static_cast<int>(std::count_if(data_->exemplars.begin(), data_->exemplars.end(),
                                        [](const auto& x) { return !x.smudge; }));
}
int InteractionIndex::smudgeCount() const {
  return static_cast<int>(data_->exemplars.size()) - smearCount();
}
const std::vector<std::string>& InteractionIndex::skipped() const { return data_->skipped; }
bool InteractionIndex::transparent() const { return data_->filter_votes > data_->cover_votes; }

}  // namespace realbrush::runtime
