// The synthetic test medium as a library for the painting app's tests, in memory.
#pragma once

#include <memory>

#include "realbrush/runtime/library_index.hpp"

namespace realbrush::test {

/// One medium "synthetic" of the synthetic stroke set; indexed once per process (the set
/// takes a moment to vectorize), a new LibraryIndex over it on every call.
std::shared_ptr<runtime::LibraryIndex> syntheticLibrary();
/// Two media: "synthetic" and "other" (the set's first five strokes only, so its strokes
/// are made of other pieces): for repainting in another medium.
std::shared_ptr<runtime::LibraryIndex> twoMediaLibrary();

}  // namespace realbrush::test
