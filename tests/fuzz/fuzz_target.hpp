// Fuzz targets (issue 18): each is a function over one input's bytes that must return
// normally for every input (bad input ends in the component's own error, caught in the
// target). Built two ways (tests/fuzz/CMakeLists.txt): with clang's libFuzzer, one program per
// target (`make fuzz`), and without it, fuzz_replay, which feeds every file of the committed
// corpus to its target as a unit test.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

namespace rbfuzz {

using Target = int (*)(const std::uint8_t* data, std::size_t size);

std::map<std::string, Target>& registry();

struct Register {
  Register(const char* name, Target t) { registry()[name] = t; }
};

}  // namespace rbfuzz

#define RB_FUZZ_TARGET(name)                                                        \
  static int rbfuzz_##name(const std::uint8_t* data, std::size_t size);           \
  static const ::rbfuzz::Register rbfuzz_register_##name(#name, &rbfuzz_##name);   \
  static int rbfuzz_##name(const std::uint8_t* data, std::size_t size)
