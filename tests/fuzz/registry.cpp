#include "fuzz_target.hpp"

namespace rbfuzz {
std::map<std::string, Target>& registry() {
  static std::map<std::string, Target> r;
  return r;
}
}  // namespace rbfuzz
