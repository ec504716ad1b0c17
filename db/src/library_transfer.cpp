// exportMedium / importFrom.
#include "library_impl.hpp"

namespace realbrush::db {

void Library::exportMedium(std::int64_t, const std::filesystem::path& dest) const {
  throw Error(dest.string() + ": export not implemented yet");
}

std::vector<std::int64_t> Library::importFrom(const std::filesystem::path& other, ImportOptions) {
  throw Error(other.string() + ": import not implemented yet");
}

}  // namespace realbrush::db
