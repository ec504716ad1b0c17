#include "realbrush/db/library.hpp"
#include "realbrush/db/records.hpp"

namespace realbrush::db {

const char* toString(Role r) {
  switch (r) {
    case Role::Shape: return "shape";
    case Role::Smear: return "smear";
    case Role::Smudge: return "smudge";
  }
  throw Error("invalid Role value " + std::to_string(static_cast<int>(r)));
}

const char* toString(ExemplarState s) {
  switch (s) {
    case ExemplarState::Annotated: return "annotated";
    case ExemplarState::Extracted: return "extracted";
    case ExemplarState::Failed: return "failed";
    case ExemplarState::Suspect: return "suspect";
  }
  throw Error("invalid ExemplarState value " + std::to_string(static_cast<int>(s)));
}

Role roleFromString(const std::string& s) {
  if (s == "shape") return Role::Shape;
  if (s == "smear") return Role::Smear;
  if (s == "smudge") return Role::Smudge;
  throw Error("unknown role '" + s + "' (expected shape, smear or smudge)");
}

ExemplarState stateFromString(const std::string& s) {
  if (s == "annotated") return ExemplarState::Annotated;
  if (s == "extracted") return ExemplarState::Extracted;
  if (s == "failed") return ExemplarState::Failed;
  if (s == "suspect") return ExemplarState::Suspect;
  throw Error("unknown exemplar state '" + s + "' (expected annotated, extracted or failed)");
}

}  // namespace realbrush::db

namespace realbrush::db {

std::string nameProblem(const std::string& name) {
  if (name.empty()) return "name is empty";
  if (name.size() > kMaxNameBytes) return "name is longer than " + std::to_string(kMaxNameBytes) + " bytes";
  if (name == "." || name == "..") return "name '" + name + "' is not a file name";
  for (unsigned char c : name) {
    if (c < 0x20 || c == 0x7f) return "name contains control characters";
    if (c == '/' || c == '\\') return "name contains '/' or '\\' (names are single path components)";
  }
  return {};
}

std::string fileNameFor(const std::string& name) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : name) {
    if (c < 0x20 || c == 0x7f || c == '/' || c == '\\' || c == '%') {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (out.empty() || out == "." || out == "..") {
    std::string esc;
    for (std::size_t i = 0; i < out.size(); ++i) esc += "%2E";
    return esc.empty() ? "%00" : esc;
  }
  // Long names stay within a file system's 255-byte component (room for ".png" and a suffix).
  if (out.size() > 240) out.resize(240);
  return out;
}

namespace {
/// Length of the well-formed UTF-8 sequence at p (n bytes left) and its code point; 0 when
/// it is not one (a stray continuation byte, an overlong form, a surrogate, past U+10FFFF, cut short).
std::size_t utf8Sequence(const unsigned char* p, std::size_t n, char32_t& cp) {
  const unsigned char c = p[0];
  std::size_t len = c >= 0xf0 && c <= 0xf4 ? 4 : c >= 0xe0 ? 3 : c >= 0xc2 && c <= 0xdf ? 2 : 0;
  if (c >= 0xf5) len = 0;
  if (len == 0 || len > n) return 0;
  cp = c & (len == 2 ? 0x1f : len == 3 ? 0x0f : 0x07);
  for (std::size_t i = 1; i < len; ++i) {
    if ((p[i] & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (p[i] & 0x3f);
  }
  if ((len == 3 && cp < 0x800) || (len == 4 && (cp < 0x10000 || cp > 0x10ffff)) || (cp >= 0xd800 && cp <= 0xdfff))
    return 0;
  return len;
}
}  // namespace

std::string printable(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  const auto escape = [&](unsigned char c) {
    out += "\\x";
    out += hex[c >> 4];
    out += hex[c & 15];
  };
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = p[i];
    if (c < 0x80) {
      if (c < 0x20 || c == 0x7f) escape(c); else out += static_cast<char>(c);
      ++i;
      continue;
    }
    char32_t cp = 0;
    const std::size_t len = utf8Sequence(p + i, text.size() - i, cp);
    // Invalid UTF-8 byte by byte; C1 controls (U+0080..U+009F: a terminal may read U+009B as
    // CSI), line/paragraph separators and the bidirectional overrides and isolates (they
    // reorder what follows on the line) as their bytes.
    const bool control = cp <= 0x9f || cp == 0x2028 || cp == 0x2029 || (cp >= 0x202a && cp <= 0x202e) ||
                         (cp >= 0x2066 && cp <= 0x2069) || cp == 0x200e || cp == 0x200f;
    if (len == 0) {
      escape(c);
      ++i;
    } else if (control) {
      for (std::size_t k = 0; k < len; ++k) escape(p[i + k]);
      i += len;
    } else {
      out.append(text, i, len);
      i += len;
    }
  }
  return out;
}

}  // namespace realbrush::db
