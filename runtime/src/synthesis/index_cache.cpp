#include "index_cache.hpp"

#include "realbrush/db/library.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <set>
#include <system_error>
#include <thread>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

// The source of the code that prepares exemplars (synthesis.cmake hashes it): a changed
// prepareFromImages or a changed entry layout gets new file names, so old entries are never read.
#ifndef REALBRUSH_INDEX_SOURCE_HASH
#define REALBRUSH_INDEX_SOURCE_HASH "unhashed"
#endif

namespace realbrush::runtime::detail {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'R', 'B', 'I', 'X', 'C', 'A', 'C', '1'};
constexpr std::uint32_t kLayout = 2;       // bump with any change of what is written below
constexpr std::uint64_t kMaxEntry = 1ull << 30;
constexpr std::uint64_t kMaxSamples = 1u << 20;
constexpr int kMaxSide = 1 << 15;

/// 64-bit checksum over the entry (not cryptographic: it finds damage; the content key is
/// the library's SHA-256). Four independent lanes, so it runs at memory speed.
std::uint64_t checksum(const std::uint8_t* p, std::size_t n) {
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

/// Every value within lo..hi (NaN is not), at memory speed.
bool allWithin(const float* f, std::size_t n, float lo, float hi) {
  std::size_t i = 0;
#ifdef __SSE2__
  const __m128 l = _mm_set1_ps(lo), h = _mm_set1_ps(hi);
  __m128 ok = _mm_castsi128_ps(_mm_set1_epi32(-1));
  for (; i + 4 <= n; i += 4) {
    const __m128 v = _mm_loadu_ps(f + i);
    ok = _mm_and_ps(ok, _mm_and_ps(_mm_cmpge_ps(v, l), _mm_cmple_ps(v, h)));  // false for NaN
  }
  if (_mm_movemask_ps(ok) != 0xf) return false;
#endif
  for (; i < n; ++i)
    if (!(f[i] >= lo && f[i] <= hi)) return false;
  return true;
}

class Writer {
 public:
  std::vector<std::uint8_t> out;
  void put(const void* p, std::size_t n) {
    const std::size_t at = out.size();
    out.resize(at + n);
    if (n) std::memcpy(out.data() + at, p, n);
  }
  template <class T>
  void pod(const T& v) {
    put(&v, sizeof(T));
  }
  void u64(std::uint64_t v) { pod(v); }
  void str(const std::string& s) {
    u64(s.size());
    put(s.data(), s.size());
  }
  void floats(const std::vector<float>& v) {
    u64(v.size());
    put(v.data(), v.size() * sizeof(float));
  }
  void mat8(const cv::Mat& m) {
    CV_Assert(!m.empty() && m.type() == CV_8UC1);
    pod(static_cast<std::int32_t>(m.rows));
    pod(static_cast<std::int32_t>(m.cols));
    for (int r = 0; r < m.rows; ++r) put(m.ptr(r), static_cast<std::size_t>(m.cols));
  }
  void mat(const cv::Mat& m) {
    CV_Assert(m.empty() || m.depth() == CV_32F);
    pod(static_cast<std::int32_t>(m.rows));
    pod(static_cast<std::int32_t>(m.cols));
    pod(static_cast<std::int32_t>(m.empty() ? 0 : m.channels()));
    for (int r = 0; r < m.rows; ++r) put(m.ptr(r), m.elemSize() * static_cast<std::size_t>(m.cols));
  }
};

struct Invalid {
  std::string why;
};

class Reader {
 public:
  Reader(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  std::size_t left() const { return n_ - at_; }
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_ + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::uint64_t u64() { return pod<std::uint64_t>(); }
  float finite() {
    const float f = pod<float>();
    if (!std::isfinite(f)) throw Invalid{"a number is not finite"};
    return f;
  }
  float range(float lo, float hi, const char* what) {
    const float f = finite();
    if (!(f >= lo && f <= hi)) throw Invalid{std::string(what) + " out of range"};
    return f;
  }
  std::string str(std::size_t cap) {
    const std::uint64_t n = u64();
    if (n > cap) throw Invalid{"text too long"};
    need(n);
    std::string s(reinterpret_cast<const char*>(p_ + at_), n);
    at_ += n;
    return s;
  }
  /// `expect` elements, each within lo..hi.
  std::vector<float> floats(std::size_t expect, float lo, float hi, const char* what) {
    if (u64() != expect) throw Invalid{std::string(what) + ": wrong count"};
    need(expect * sizeof(float));
    std::vector<float> v(expect);
    std::memcpy(v.data(), p_ + at_, expect * sizeof(float));
    at_ += expect * sizeof(float);
    for (float f : v)
      if (!std::isfinite(f) || f < lo || f > hi) throw Invalid{std::string(what) + " out of range"};
    return v;
  }
  /// A CV_8UC1 image, not empty (every value is valid).
  cv::Mat mat8(const char* what) {
    const auto rows = pod<std::int32_t>(), cols = pod<std::int32_t>();
    if (rows <= 0 || cols <= 0 || rows > kMaxSide || cols > kMaxSide) throw Invalid{std::string(what) + ": bad size"};
    const std::size_t bytes = std::size_t(rows) * std::size_t(cols);
    need(bytes);
    cv::Mat m(rows, cols, CV_8UC1);
    std::memcpy(m.data, p_ + at_, bytes);
    at_ += bytes;
    return m;
  }
  /// A CV_32F image of `channels` channels (0: any of 1..4) or empty, every value within lo..hi.
  cv::Mat mat(float lo, float hi, const char* what, int channels = 1) {
    const auto rows = pod<std::int32_t>(), cols = pod<std::int32_t>(), ch = pod<std::int32_t>();
    if (rows < 0 || cols < 0 || rows > kMaxSide || cols > kMaxSide || (rows == 0) != (cols == 0) ||
        (rows == 0 ? ch != 0 : channels ? ch != channels : (ch < 1 || ch > 4)))
      throw Invalid{std::string(what) + ": bad size"};
    if (rows == 0) return {};
    const std::size_t bytes = std::size_t(rows) * std::size_t(cols) * std::size_t(ch) * sizeof(float);
    need(bytes);
    cv::Mat m(rows, cols, CV_MAKETYPE(CV_32F, ch));
    std::memcpy(m.data, p_ + at_, bytes);
    at_ += bytes;
    if (!allWithin(m.ptr<float>(), m.total() * std::size_t(ch), lo, hi)) throw Invalid{std::string(what) + " out of range"};  // NaN too
    return m;
  }

 private:
  void need(std::uint64_t k) const {
    if (k > n_ - at_) throw Invalid{"entry is cut short"};
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t at_ = 0;
};

// The crop-frame opacity pyramid (8-bit), each level half the size of the one before.
void writePhotoOpacity(Writer& w, const IndexedExemplar& x) {
  w.u64(x.photo_opacity.size());
  for (const cv::Mat& o : x.photo_opacity) w.mat8(o);
}
void readPhotoOpacity(Reader& r, IndexedExemplar& x) {
  const std::uint64_t levels = r.u64();
  if (levels > 16) throw Invalid{"too many opacity levels"};
  for (std::uint64_t i = 0; i < levels; ++i) {
    cv::Mat o = r.mat8("photo opacity");
    if (i > 0) {
      const cv::Mat& up = x.photo_opacity.back();
      if (o.cols != (up.cols + 1) / 2 || o.rows != (up.rows + 1) / 2) throw Invalid{"photo opacity: bad level size"};
    }
    x.photo_opacity.push_back(std::move(o));
  }
}

void writeExemplar(Writer& w, const IndexedExemplar& x) {
  const ExemplarSummary& s = x.summary;
  w.pod(s.samples);
  w.pod(s.length);
  w.pod(s.median_width);
  w.pod(s.paper_lightness);
  w.pod(s.ink_lightness);
  w.pod(s.folded_samples);
  const Samples& m = x.samples;
  w.u64(m.t.size());
  for (const Sample& t : m.t)
    for (const cv::Point2f& q : {t.x, t.l, t.r}) w.pod(q.x), w.pod(q.y);
  w.floats(m.width);
  w.floats(m.arc);
  w.pod(m.length);
  w.pod(m.spacing);
  w.pod(m.ref_width);
  w.pod(static_cast<std::int32_t>(x.texels_per_sample));
  w.mat(x.opacity);
  w.mat(x.chroma);
  writePhotoOpacity(w, x);
  w.u64(x.appearance.size());
  for (const auto& a : x.appearance) w.floats(a);
  w.pod(x.paint_fraction);
  w.floats(x.rib_left);
  w.floats(x.rib_right);
  w.floats(x.course_left);
  w.floats(x.course_right);
  w.pod(x.median_rib_width);
  w.floats(x.folded);
}

// Bounds as prepareFromImages makes them (crops are at most kMaxSide px; widths at most 600
// px of paint): anything else is not an entry this program wrote.
IndexedExemplar readExemplar(Reader& r, const IndexParams& p) {
  constexpr float kCoord = 1e6f;
  IndexedExemplar x;
  ExemplarSummary& s = x.summary;
  s.samples = r.pod<int>();
  s.length = r.pod<double>();
  if (!std::isfinite(s.length) || s.length <= 0 || s.length > 1e7) throw Invalid{"length out of range"};
  s.median_width = r.range(1.f, 600.f, "median width");
  s.paper_lightness = r.range(-1.f, 101.f, "paper lightness");
  s.ink_lightness = r.range(-1.f, 101.f, "ink lightness");
  s.folded_samples = r.pod<int>();
  Samples& m = x.samples;
  const std::uint64_t n = r.u64();
  if (n < 4 || n > kMaxSamples || std::uint64_t(s.samples) != n) throw Invalid{"sample count out of range"};
  if (s.folded_samples < 0 || std::uint64_t(s.folded_samples) > n) throw Invalid{"folded samples out of range"};
  m.t.resize(n);
  for (Sample& t : m.t)
    for (cv::Point2f* q : {&t.x, &t.l, &t.r}) q->x = r.range(-kCoord, kCoord, "sample"), q->y = r.range(-kCoord, kCoord, "sample");
  m.width = r.floats(n, 0.f, kCoord, "width");
  m.arc = r.floats(n, -kCoord, kCoord, "arc");
  m.length = r.range(0.f, kCoord, "spine length");
  m.spacing = r.range(1.f, 32.f, "spacing");
  m.ref_width = r.range(1.f, 600.f, "reference width");
  x.texels_per_sample = r.pod<std::int32_t>();
  if (x.texels_per_sample < 1 || x.texels_per_sample > 32) throw Invalid{"texels per sample out of range"};
  x.opacity = r.mat(0.f, 1.f, "opacity");
  if (x.opacity.rows < 9 || x.opacity.rows > 513 ||
      std::uint64_t(x.opacity.cols) != (n - 1) * std::uint64_t(x.texels_per_sample) + 1)
    throw Invalid{"opacity grid does not fit the samples"};
  x.chroma = r.mat(-1e3f, 1e3f, "chroma", 0);
  if (!x.chroma.empty() && x.chroma.size() != x.opacity.size()) throw Invalid{"chroma grid does not fit the opacity"};
  readPhotoOpacity(r, x);
  if (r.u64() != n) throw Invalid{"appearance count"};
  x.appearance.resize(n);
  for (auto& a : x.appearance) a = r.floats(std::size_t(std::max(1, p.appearance_bins)), 0.f, 1e3f, "appearance");
  x.paint_fraction = r.range(0.f, 1.f, "paint fraction");
  x.rib_left = r.floats(n, 0.f, kCoord, "rib");
  x.rib_right = r.floats(n, 0.f, kCoord, "rib");
  x.course_left = r.floats(n, 0.f, kCoord, "course");
  x.course_right = r.floats(n, 0.f, kCoord, "course");
  x.median_rib_width = r.range(1.f, kCoord, "rib width");
  x.folded = r.floats(n, 0.f, 1.f, "folded");
  return x;
}

std::string hex64(std::uint64_t v) {
  static const char* hex = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, v >>= 4) s[std::size_t(i)] = hex[v & 15];
  return s;
}

}  // namespace

std::optional<fs::path> indexCacheDir() {
  if (const char* e = std::getenv("REALBRUSH_INDEX_CACHE")) {
    if (!*e || std::strcmp(e, "off") == 0) return std::nullopt;
    return fs::path(e);
  }
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x == '/') return fs::path(x) / "realbrush" / "index";
  if (const char* h = std::getenv("HOME"); h && *h == '/') return fs::path(h) / ".cache" / "realbrush" / "index";
  return std::nullopt;
}

std::string cacheEntryName(const std::string& digest, const IndexParams& p) {
  // The parameters that shape a prepared exemplar, and the code that prepares it.
  const std::string what = std::string(REALBRUSH_INDEX_SOURCE_HASH) + "/" + CV_VERSION + "/" +
                           std::to_string(kLayout) + "/" + std::to_string(p.version) + "/" +
                           hex64(std::bit_cast<std::uint64_t>(p.sample_spacing)) + "/" +
                           std::to_string(p.appearance_bins);
  return digest + "-" + hex64(checksum(reinterpret_cast<const std::uint8_t*>(what.data()), what.size())) + ".rbx";
}

namespace {

/// magic, payload size, entry name, body(w), checksum.
std::vector<std::uint8_t> frame(const std::string& entry_name, const std::function<void(Writer&)>& body) {
  Writer w;
  w.put(kMagic, sizeof kMagic);
  w.u64(0);  // payload size, filled below
  w.str(entry_name);
  body(w);
  const std::uint64_t payload = w.out.size() - 16;
  std::memcpy(w.out.data() + 8, &payload, 8);
  w.u64(checksum(w.out.data(), w.out.size()));
  return std::move(w.out);
}

/// Checks the framing and checksum, then parses the body with read(r); nullopt with `why`.
template <class T>
std::optional<T> unframe(const std::uint8_t* bytes, std::size_t size, const std::string& entry_name, std::string* why,
                         const std::function<T(Reader&)>& read) {
  const auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return std::optional<T>();
  };
  if (size < 24 || std::memcmp(bytes, kMagic, sizeof kMagic) != 0) return fail("not a cache entry");
  std::uint64_t payload = 0, sum = 0;
  std::memcpy(&payload, bytes + 8, 8);
  if (payload != size - 24) return fail("entry size does not match its header");
  std::memcpy(&sum, bytes + size - 8, 8);
  if (sum != checksum(bytes, size - 8)) return fail("checksum mismatch");
  try {
    Reader r(bytes + 16, payload);
    if (r.str(256) != entry_name) return fail("entry is another exemplar's");
    T t = read(r);
    if (r.left() != 0) return fail("bytes left over");
    return t;
  } catch (const Invalid& e) {
    return fail(e.why);
  } catch (const std::bad_alloc&) {
    return fail("too large");
  }
}

/// The whole file, read (not mapped: a file cut short by someone else while mapped would be a
/// SIGBUS); nullopt, and the file removed, when it is not a readable regular file.
std::optional<std::pair<std::unique_ptr<std::uint8_t[]>, std::size_t>> readWhole(const fs::path& file) {
  std::error_code ec;
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return std::nullopt;
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || std::uint64_t(st.st_size) > kMaxEntry) {
    ::close(fd);
    fs::remove(file, ec);
    return std::nullopt;
  }
  const auto size = std::size_t(st.st_size);
  std::unique_ptr<std::uint8_t[]> bytes(new std::uint8_t[size + 1]);  // not zeroed: read over
  std::size_t done = 0;
  while (done < size) {
    const ssize_t k = ::read(fd, bytes.get() + done, size - done);
    if (k <= 0) break;
    done += std::size_t(k);
  }
  ::close(fd);
  if (done != size) return std::nullopt;
  return std::make_pair(std::move(bytes), size);
}

bool writeEntry(const fs::path& dir, const std::string& entry_name, const std::vector<std::uint8_t>& bytes);

}  // namespace

std::vector<std::uint8_t> encodeCachedExemplar(const CachedExemplar& c, const std::string& entry_name) {
  return frame(entry_name, [&](Writer& w) {
    w.pod(static_cast<std::uint8_t>(c.usable));
    if (c.usable) writeExemplar(w, c.x);
    else w.str(c.failure);
  });
}

std::optional<CachedExemplar> decodeCachedExemplar(const std::uint8_t* bytes, std::size_t size,
                                                   const std::string& entry_name, const IndexParams& p,
                                                   std::string* why) {
  return unframe<CachedExemplar>(bytes, size, entry_name, why, [&](Reader& r) {
    CachedExemplar c;
    const auto usable = r.pod<std::uint8_t>();
    if (usable > 1) throw Invalid{"bad entry kind"};
    c.usable = usable == 1;
    if (c.usable) c.x = readExemplar(r, p);
    else c.failure = r.str(4096);
    return c;
  });
}

std::optional<CachedExemplar> readCachedExemplar(const fs::path& dir, const std::string& entry_name,
                                                 const IndexParams& p) {
  const fs::path file = dir / entry_name;
  auto bytes = readWhole(file);
  if (!bytes) return std::nullopt;
  auto c = decodeCachedExemplar(bytes->first.get(), bytes->second, entry_name, p);
  std::error_code ec;
  if (!c) fs::remove(file, ec);  // damaged or foreign: rebuilt and rewritten by the caller
  return c;
}

bool writeCachedExemplar(const fs::path& dir, const std::string& entry_name, const CachedExemplar& c) {
  return writeEntry(dir, entry_name, encodeCachedExemplar(c, entry_name));
}

namespace {
bool writeEntry(const fs::path& dir, const std::string& entry_name, const std::vector<std::uint8_t>& bytes) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return false;
  const fs::path tmp = dir / (entry_name + ".tmp-" + std::to_string(::getpid()) + "-" +
                              hex64(reinterpret_cast<std::uintptr_t>(&bytes)));
  const int fd = ::open(tmp.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t k = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (k <= 0) break;
    done += std::size_t(k);
  }
  const bool ok = done == bytes.size() && ::close(fd) == 0;
  if (!ok || ::rename(tmp.c_str(), (dir / entry_name).c_str()) != 0) {
    if (done != bytes.size()) ::close(fd);
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}
}  // namespace

// --- smear and smudge pairs --------------------------------------------------------------

std::vector<std::uint8_t> encodeCachedInteraction(const InteractionExemplar& x, const std::string& entry_name) {
  return frame(entry_name, [&](Writer& w) {
    w.pod(static_cast<std::uint8_t>(x.smudge));
    w.pod(static_cast<std::uint8_t>(x.has_before));
    w.mat(x.feature);
    w.mat(x.feature_mirror);
    w.mat(x.op);
    w.mat(x.attenuation);
    w.pod(x.trailing_ratio);
  });
}

std::optional<InteractionExemplar> decodeCachedInteraction(const std::uint8_t* bytes, std::size_t size,
                                                           const std::string& entry_name, std::string* why) {
  return unframe<InteractionExemplar>(bytes, size, entry_name, why, [&](Reader& r) {
    InteractionExemplar x;
    const auto smudge = r.pod<std::uint8_t>(), before = r.pod<std::uint8_t>();
    if (smudge > 1 || before > 1) throw Invalid{"bad flags"};
    x.smudge = smudge == 1;
    x.has_before = before == 1;
    // As prepareInteraction makes them: the stored feature (within 0..1) and its mirror, the
    // canonical operator grid and, for a smudge, its attenuation.
    x.feature = r.mat(-1e-3f, 1.f + 1e-3f, "feature");
    if (x.feature.cols < 4 || x.feature.cols > 1024 || x.feature.rows != 2 * x.feature.cols)
      throw Invalid{"feature is not size x 2 size"};
    x.feature_mirror = r.mat(-1e-3f, 1.f + 1e-3f, "mirrored feature");
    if (x.feature_mirror.size() != x.feature.size()) throw Invalid{"mirrored feature size"};
    x.op = r.mat(-1e3f, 1e3f, "operator");
    if (x.op.rows != kGridT || x.op.cols != kGridS) throw Invalid{"operator grid size"};
    x.attenuation = r.mat(-1e3f, 1e3f, "attenuation");
    if (x.smudge ? x.attenuation.size() != x.op.size() : !x.attenuation.empty())
      throw Invalid{"attenuation grid size"};
    x.trailing_ratio = r.range(0.f, 20.f, "trailing ratio");
    return x;
  });
}

InteractionExemplar cachedInteraction(const db::Library& lib, const db::Exemplar& e,
                                      const std::function<InteractionExemplar()>& build) {
  const std::optional<fs::path> dir = indexCacheDir();
  std::string name;
  if (dir) {
    try {
      IndexParams none;
      none.version = -1;  // not a shape index: its own names
      name = cacheEntryName(lib.derivedDigest(e.id, {}), none);
    } catch (const std::exception&) {
      name.clear();  // unreadable records: building names the problem
    }
  }
  if (!name.empty()) {
    const fs::path file = *dir / name;
    if (auto bytes = readWhole(file)) {
      if (auto x = decodeCachedInteraction(bytes->first.get(), bytes->second, name)) {
        x->id = e.id;
        x->name = e.name;
        return std::move(*x);
      }
      std::error_code ec;
      fs::remove(file, ec);
    }
  }
  InteractionExemplar x = build();
  if (!name.empty()) writeEntry(*dir, name, encodeCachedInteraction(x, name));
  return x;
}

void pruneCache(const fs::path& dir, const std::vector<std::string>& current) {
  std::set<std::string> keep, digests;
  for (const std::string& n : current) {
    if (n.empty()) continue;
    keep.insert(n);
    digests.insert(n.substr(0, n.find('-')));
  }
  std::error_code ec;
  const auto day_ago = fs::file_time_type::clock::now() - std::chrono::hours(24);
  std::vector<fs::path> old;
  for (const auto& f : fs::directory_iterator(dir, ec)) {
    const std::string n = f.path().filename().string();
    const auto dash = n.find('-');
    if (dash == std::string::npos) continue;
    if (n.find(".tmp-") != std::string::npos) {
      if (f.last_write_time(ec) < day_ago) old.push_back(f.path());
    } else if (n.size() > 4 && n.compare(n.size() - 4, 4, ".rbx") == 0 && digests.count(n.substr(0, dash)) &&
               !keep.count(n)) {
      old.push_back(f.path());
    }
  }
  for (const auto& f : old) fs::remove(f, ec);
}

void parallelFor(std::size_t n, const std::function<void(std::size_t)>& fn) {
  const std::size_t threads = std::min<std::size_t>({n, std::max(1u, std::thread::hardware_concurrency()), 16});
  if (threads < 2) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < n;) fn(i);
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

}  // namespace realbrush::runtime::detail
