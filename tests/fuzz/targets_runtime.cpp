// Fuzz target for the index cache's entries (files in a cache folder anyone may write).
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_target.hpp"
#include "index_cache.hpp"
#include "realbrush/runtime/exemplar_data.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/script.hpp"

namespace rt = realbrush::runtime;

namespace {

// The index cache's checksum (index_cache.cpp): the target frames each input as an entry, so
// the fuzzer's bytes reach the parser instead of stopping at "checksum mismatch". The
// cache_entry_seed replay (tests/fuzz/CMakeLists.txt) fails if this copy drifts from it.
std::uint64_t cacheChecksum(const std::uint8_t* p, std::size_t n) {
  constexpr std::uint64_t k1 = 0xff51afd7ed558ccdull, k2 = 0xc4ceb9fe1a85ec53ull;
  std::uint64_t h[4] = {0x9e3779b97f4a7c15ull ^ n, 0x243f6a8885a308d3ull, 0x13198a2e03707344ull, 0xa4093822299f31d0ull};
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32)
    for (int l = 0; l < 4; ++l) {
      std::uint64_t w;
      std::memcpy(&w, p + i + 8 * l, 8);
      h[l] = std::rotl(h[l] ^ (w * k1), 29) * k2;
    }
  std::uint64_t r = h[0] ^ std::rotl(h[1], 17) ^ std::rotl(h[2], 34) ^ std::rotl(h[3], 51);
  for (; i < n; ++i) r = (r ^ p[i]) * 0x100000001b3ull;
  r ^= r >> 33;
  r *= k1;
  return r ^ (r >> 33);
}

const char kEntryName[] = "fuzz-entry.rbx";

/// Input: one byte (even: a shape exemplar's entry, odd: an interaction pair's) and the body
/// after the entry name. Framed as index_cache.cpp frames it: magic, payload size, name, body,
/// checksum.
std::vector<std::uint8_t> frame(const std::uint8_t* body, std::size_t n) {
  std::vector<std::uint8_t> out(16);
  std::memcpy(out.data(), "RBIXCAC1", 8);
  const std::uint64_t name_len = sizeof kEntryName - 1;
  out.resize(out.size() + 8);
  std::memcpy(out.data() + 16, &name_len, 8);
  out.insert(out.end(), kEntryName, kEntryName + name_len);
  out.insert(out.end(), body, body + n);
  const std::uint64_t payload = out.size() - 16;
  std::memcpy(out.data() + 8, &payload, 8);
  const std::uint64_t sum = cacheChecksum(out.data(), out.size());
  out.resize(out.size() + 8);
  std::memcpy(out.data() + out.size() - 8, &sum, 8);
  return out;
}

bool decodeEntry(const std::uint8_t* data, std::size_t size, std::string* why) {
  if (size < 1) return false;
  const std::vector<std::uint8_t> e = frame(data + 1, size - 1);
  if (data[0] % 2 == 0) return rt::detail::decodeCachedExemplar(e.data(), e.size(), kEntryName, rt::IndexParams{}, why).has_value();
  return rt::detail::decodeCachedInteraction(e.data(), e.size(), kEntryName, why).has_value();
}

}  // namespace

// An index-cache entry: every size, offset and number in it is checked (nullopt), never trusted.
RB_FUZZ_TARGET(cache_entry) {
  std::string why;
  (void)decodeEntry(data, size, &why);
  return 0;
}

// Replay only: a seed made from a real entry must decode (the framing above still matches).
RB_FUZZ_TARGET(cache_entry_seed) {
  std::string why;
  if (!decodeEntry(data, size, &why)) {
    std::fprintf(stderr, "cache_entry_seed: a real entry does not decode through the fuzz framing: %s\n", why.c_str());
    std::abort();
  }
  return 0;
}
