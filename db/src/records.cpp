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
