// In-memory index of one medium's shape exemplars (§5): loaded from a library file once, so
// painting never touches SQL. Per-sample features (turning angle, width, distance to the
// endpoints; appearance across the width) and a kd-tree over them.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "realbrush/runtime/geometry.hpp"

namespace realbrush::db {
class Library;
}

namespace realbrush::runtime {

/// A medium cannot be painted with: unknown, or none of its exemplars usable.
class IndexError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parameters of the index. Version 1.
struct IndexParams {
  int version = 1;
  /// Least px between matching samples. Samples are a tenth of a stroke's rib width apart
  /// (exemplars and queries alike, so matching is scale free), never closer than this.
  double sample_spacing = 1.5;
  int appearance_bins = 8;      ///< intensity samples across the width per sample
  /// Prepared exemplars are kept in the index cache, keyed by their stored records' SHA-256,
  /// so a medium loads without decoding images ($REALBRUSH_INDEX_CACHE names the folder,
  /// "off" switches it off; default $XDG_CACHE_HOME/realbrush/index). Same index either way.
  bool use_cache = true;
};

/// Summary of one indexed exemplar (what a trace or a report shows).
struct ExemplarSummary {
  std::int64_t id = 0;
  std::string name;
  int samples = 0;          ///< matching samples, end extensions included
  double length = 0;        ///< spine length, px
  float median_width = 0;   ///< px
  double turning = 0;       ///< total absolute turning, radians
  float paper_lightness = 0, ink_lightness = 0;
  int folded_samples = 0;   ///< samples where the ribs cross or run backwards (matching avoids them)
};

namespace detail {
struct IndexData;  // private: src/synthesis/index_data.hpp
}
class InteractionIndex;  // stroke_interaction.hpp

class MediumIndex {
 public:
  /// Loads every extracted shape exemplar of `medium`. Exemplars with broken data are
  /// skipped and reported in skipped(); throws IndexError when the medium is unknown or
  /// none is usable. `library` may be closed afterwards.
  static MediumIndex load(const db::Library& library, const std::string& medium,
                          const IndexParams& params = {});
  static MediumIndex load(const std::filesystem::path& library_file, const std::string& medium,
                          const IndexParams& params = {});

  /// An index built in memory (tests, embedders): exemplars already prepared.
  static MediumIndex fromData(std::shared_ptr<detail::IndexData> data);

  const std::string& medium() const;
  const IndexParams& params() const;
  std::vector<ExemplarSummary> exemplars() const;
  /// "exemplar 'name' (id N): what is wrong" for every exemplar left out.
  const std::vector<std::string>& skipped() const;
  /// Median stroke width over the medium's samples, px: the default brush width.
  float typicalWidth() const;
  /// The same index without one exemplar (hold-one-out tests). Throws IndexError when that
  /// would leave none.
  MediumIndex without(const std::string& exemplar_name) const;

  const detail::IndexData& data() const { return *data_; }

 private:
  explicit MediumIndex(std::shared_ptr<const detail::IndexData> d) : data_(std::move(d)) {}
  std::shared_ptr<const detail::IndexData> data_;
};

/// Media of one library file loaded on demand, each once.
class LibraryIndex {
 public:
  explicit LibraryIndex(const std::filesystem::path& library_file, IndexParams params = {});
  /// Media already in memory (tests, embedders); no library file behind them.
  explicit LibraryIndex(std::vector<MediumIndex> media);
  ~LibraryIndex();
  LibraryIndex(LibraryIndex&&) noexcept;
  /// Throws IndexError naming the medium and listing the library's media when unknown.
  const MediumIndex& medium(const std::string& name);
  /// The medium's smear and smudge exemplars (§6), loaded on first use; empty for media
  /// given in memory without any and for media without pairs.
  const InteractionIndex& interactions(const std::string& name);
  std::vector<std::string> mediaNames() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace realbrush::runtime
