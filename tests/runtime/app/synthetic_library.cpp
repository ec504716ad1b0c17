#include "synthetic_library.hpp"

#include <vector>

#include "synthetic_media.hpp"

namespace realbrush::test {

std::shared_ptr<runtime::LibraryIndex> syntheticLibrary() {
  static const runtime::MediumIndex medium = indexOf(syntheticSet(), "synthetic");
  std::vector<runtime::MediumIndex> media{medium};
  return std::make_shared<runtime::LibraryIndex>(std::move(media));
}

}  // namespace realbrush::test
