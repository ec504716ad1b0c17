// Library::derivedDigest: a content hash of derived records as stored (PNG bytes and JSON
// text, never decoded), so that what is computed from them can be cached and known stale.
#include <openssl/evp.h>

#include <memory>

#include "library_impl.hpp"

namespace realbrush::db {

std::string Library::derivedDigest(std::int64_t exemplar_id, const std::vector<std::string>& names) const {
  const Impl& im = *impl_;
  const std::string what = im.exemplarLabel(exemplar_id) + ": digest of derived data";
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), &EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) im.fail(what, "SHA-256 failed");
  const auto feed = [&](const void* p, std::size_t n) {
    if (n > 0 && EVP_DigestUpdate(ctx.get(), p, n) != 1) im.fail(what, "SHA-256 failed");
  };
  // Each field framed by its length (and absence marked), so no two record sets hash alike.
  const auto field = [&](const void* p, std::int64_t n) {
    feed(&n, sizeof n);
    if (n > 0) feed(p, static_cast<std::size_t>(n));
  };
  std::vector<std::string> all;
  if (names.empty()) {
    auto n = im.stmt("SELECT name FROM derived WHERE exemplar_id = ? ORDER BY name", what);
    n.bind(1, exemplar_id);
    while (n.step()) all.push_back(n.text(0));
  }
  auto s = im.stmt("SELECT image, json FROM derived WHERE exemplar_id = ? AND name = ?", what);
  for (const std::string& name : names.empty() ? all : names) {
    s.bind(1, exemplar_id).bind(2, name);
    field(name.data(), static_cast<std::int64_t>(name.size()));
    if (!s.step()) {
      field(nullptr, -1);  // no such record
    } else {
      for (int col = 0; col < 2; ++col) {
        if (s.isNull(col)) {
          field(nullptr, -2);
          continue;
        }
        // Pointers into SQLite's row: the blob is hashed where it lies, not copied.
        const void* p = col == 0 ? sqlite3_column_blob(s.handle(), col) : sqlite3_column_text(s.handle(), col);
        field(p, s.bytes(col));
      }
    }
    s.reset();
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_DigestFinal_ex(ctx.get(), md, &n) != 1) im.fail(what, "SHA-256 failed");
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < n; ++i) {
    out += hex[md[i] >> 4];
    out += hex[md[i] & 15];
  }
  return out;
}

}  // namespace realbrush::db
