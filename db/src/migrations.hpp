// The numbered schema steps, embedded from db/migrations at build time.
#pragma once

#include <vector>

namespace realbrush::db::detail {

struct Migration {
  int version;       ///< schema version after this step (its file number)
  const char* file;  ///< e.g. "0001_initial.sql", for messages
  const char* sql;
};

/// All steps in order; migrations()[i].version == i + 1.
const std::vector<Migration>& migrations();

}  // namespace realbrush::db::detail
