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

std::string printable(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (unsigned char c : text) {
    if (c < 0x20 || c == 0x7f) {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

}  // namespace realbrush::db
