// Loading a media library for the app: every medium's index and interaction exemplars, once,
// off the GUI thread (1-2 s per medium). Plain C++; the window runs it through QtConcurrent.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "realbrush/runtime/library_index.hpp"

namespace realbrush::app {

struct MediumInfo {
  std::string name;
  bool usable = false;       ///< has usable shape exemplars
  std::string error;         ///< why not, when !usable
  float typical_width = 0;   ///< px: the default brush width
  int exemplars = 0;
  int smear_exemplars = 0;   ///< 0: paint strokes do not smear
  int smudge_exemplars = 0;  ///< 0: the finger is refused
  double load_ms = 0;
};

struct LoadedLibrary {
  std::filesystem::path file;
  std::shared_ptr<runtime::LibraryIndex> index;  ///< null when the file could not be opened
  std::vector<MediumInfo> media;
  std::string error;  ///< names the file; empty on success
  double milliseconds = 0;
  bool ok() const { return index != nullptr && error.empty(); }
};

/// Opens `file` and loads every medium (shape index + interactions). Never throws: a missing
/// or broken file gives `error`, a broken medium is listed unusable with its reason.
/// `progress(done, total, medium)` is called before each medium (from the calling thread).
LoadedLibrary loadLibrary(const std::filesystem::path& file,
                          const std::function<void(int, int, const std::string&)>& progress = {});

/// The same for media already in memory (tests, embedders).
LoadedLibrary describeLibrary(std::shared_ptr<runtime::LibraryIndex> index, const std::string& label);

}  // namespace realbrush::app
