// libFuzzer entry of one target (RB_FUZZ_NAME, set per program by CMake).
#include <cstdio>
#include <cstdlib>

#include "fuzz_target.hpp"

#define RB_STR2(x) #x
#define RB_STR(x) RB_STR2(x)

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const rbfuzz::Target t = [] {
    auto it = rbfuzz::registry().find(RB_STR(RB_FUZZ_NAME));
    if (it == rbfuzz::registry().end()) {
      std::fprintf(stderr, "no fuzz target %s\n", RB_STR(RB_FUZZ_NAME));
      std::abort();
    }
    return it->second;
  }();
  return t(data, size);
}
