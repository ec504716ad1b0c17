#include "realbrush/app/library_loader.hpp"

#include <chrono>
#include <system_error>

#include "realbrush/runtime/stroke_interaction.hpp"

namespace fs = std::filesystem;

namespace realbrush::app {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

MediumInfo describe(runtime::LibraryIndex& index, const std::string& name) {
  MediumInfo m;
  m.name = name;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    const runtime::MediumIndex& mi = index.medium(name);
    m.typical_width = mi.typicalWidth();
    m.exemplars = static_cast<int>(mi.exemplars().size());
    const runtime::InteractionIndex& ii = index.interactions(name);
    m.smear_exemplars = ii.smearCount();
    m.smudge_exemplars = ii.smudgeCount();
    m.usable = true;
  } catch (const std::exception& e) {
    m.error = e.what();
  }
  m.load_ms = msSince(t0);
  return m;
}

}  // namespace

LoadedLibrary loadLibrary(const fs::path& file, const std::function<void(int, int, const std::string&)>& progress) {
  LoadedLibrary out;
  out.file = file;
  const auto t0 = std::chrono::steady_clock::now();
  std::error_code ec;
  if (!fs::exists(file, ec)) {
    out.error = file.string() + ": no such library file";
    return out;
  }
  if (fs::is_directory(file, ec)) {
    out.error = file.string() + ": is a folder, not a library file (.rblib)";
    return out;
  }
  std::shared_ptr<runtime::LibraryIndex> index;
  std::vector<std::string> names;
  try {
    index = std::make_shared<runtime::LibraryIndex>(file);
    names = index->mediaNames();
  } catch (const std::exception& e) {
    out.error = file.string() + ": cannot open as a media library (" + e.what() + ")";
    return out;
  }
  int done = 0;
  for (const std::string& n : names) {
    if (progress) progress(done, static_cast<int>(names.size()), n);
    out.media.push_back(describe(*index, n));
    ++done;
  }
  if (progress) progress(done, static_cast<int>(names.size()), {});
  bool any = false;
  for (const MediumInfo& m : out.media) any = any || m.usable;
  out.milliseconds = msSince(t0);
  if (!any) {
    out.error = file.string() + (names.empty() ? ": holds no media" : ": no medium has usable extracted exemplars"
                                                                     " (run rb-annotate extract on it?)");
    return out;
  }
  out.index = std::move(index);
  return out;
}

LoadedLibrary describeLibrary(std::shared_ptr<runtime::LibraryIndex> index, const std::string& label) {
  LoadedLibrary out;
  out.file = label;
  const auto t0 = std::chrono::steady_clock::now();
  for (const std::string& n : index->mediaNames()) out.media.push_back(describe(*index, n));
  out.index = std::move(index);
  out.milliseconds = msSince(t0);
  return out;
}

}  // namespace realbrush::app
