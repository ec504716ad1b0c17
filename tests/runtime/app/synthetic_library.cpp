#include "synthetic_library.hpp"

#include <vector>

#include "synthetic_media.hpp"

namespace realbrush::test {

namespace {
const runtime::MediumIndex& synthetic() {
  static const runtime::MediumIndex medium = indexOf(syntheticSet(), "synthetic");
  return medium;
}
}  // namespace

std::shared_ptr<runtime::LibraryIndex> syntheticLibrary() {
  std::vector<runtime::MediumIndex> media{synthetic()};
  return std::make_shared<runtime::LibraryIndex>(std::move(media));
}

std::shared_ptr<runtime::LibraryIndex> twoMediaLibrary() {
  static const runtime::MediumIndex other = [] {
    std::vector<SyntheticStroke> set = syntheticSet();
    set.resize(5);
    return indexOf(set, "other");
  }();
  std::vector<runtime::MediumIndex> media{synthetic(), other};
  return std::make_shared<runtime::LibraryIndex>(std::move(media));
}

}  // namespace realbrush::test
