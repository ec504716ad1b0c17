// Private: a cache of prepared exemplars (what prepareFromImages builds from an exemplar's
// decoded images), so a medium loads without decoding images or rebuilding its grids.
//
// One file per exemplar, named by a content key: the SHA-256 of the exemplar's stored
// derived records (db::Library::derivedDigest), the index parameters, and the source of the
// code that prepares exemplars (a changed prepareFromImages never reads an old entry).
// Copies of a library share entries; a re-extracted exemplar gets a new key.
//
// Cache files are untrusted input, like the library: every size, offset and number is checked
// and a checksum covers the whole entry. An entry that fails any check is rebuilt from the
// library and rewritten, never used. Writes go to a temp file renamed into place; a cache
// that cannot be written (read-only, full disk) only costs the time to rebuild.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "../interaction/interaction_data.hpp"
#include "index_data.hpp"

namespace realbrush::db {
class Library;
struct Exemplar;
}  // namespace realbrush::db

namespace realbrush::runtime::detail {

/// The cache folder: $REALBRUSH_INDEX_CACHE ("off" or empty: no cache), else
/// $XDG_CACHE_HOME/realbrush/index, else $HOME/.cache/realbrush/index; nullopt: no cache.
std::optional<std::filesystem::path> indexCacheDir();

/// One cached result: the prepared exemplar, or why the exemplar cannot be indexed (so a
/// broken exemplar is not decoded again on every load either).
struct CachedExemplar {
  bool usable = false;
  std::string failure;  ///< when not usable: the GeometryError's text
  IndexedExemplar x;    ///< when usable: summary.id and name are the caller's to set
};

/// File name of the entry for an exemplar whose stored derived records hash to `digest`.
std::string cacheEntryName(const std::string& digest, const IndexParams& p);

/// Serialized entry (checksummed) and its parse. decodeCachedExemplar returns nullopt with
/// `why` set when anything is out of bounds, inconsistent, not finite or fails the checksum.
std::vector<std::uint8_t> encodeCachedExemplar(const CachedExemplar& c, const std::string& entry_name);
std::optional<CachedExemplar> decodeCachedExemplar(const std::uint8_t* bytes, std::size_t size,
                                                   const std::string& entry_name, const IndexParams& p,
                                                   std::string* why = nullptr);

/// Reads dir/entry_name; nullopt when absent or invalid (an invalid file is removed).
std::optional<CachedExemplar> readCachedExemplar(const std::filesystem::path& dir, const std::string& entry_name,
                                                 const IndexParams& p);
/// Writes dir/entry_name through a temp file and a rename; false (and nothing left behind)
/// when it cannot.
bool writeCachedExemplar(const std::filesystem::path& dir, const std::string& entry_name, const CachedExemplar& c);

/// A medium's smear or smudge pair as InteractionIndex holds it, from the cache where the
/// pair's stored records hash to an entry, else build() (whose exceptions pass through: a
/// broken pair is not cached) and cached. Used by InteractionIndex::load.
InteractionExemplar cachedInteraction(const db::Library& lib, const db::Exemplar& e,
                                      const std::function<InteractionExemplar()>& build);
/// Its entry's serialization (checksummed) and parse, as for shape exemplars.
std::vector<std::uint8_t> encodeCachedInteraction(const InteractionExemplar& x, const std::string& entry_name);
std::optional<InteractionExemplar> decodeCachedInteraction(const std::uint8_t* bytes, std::size_t size,
                                                           const std::string& entry_name, std::string* why = nullptr);

/// Removes entries for the same content written by other builds or parameters (same digest,
/// another name) of the entries `current` names, and temp files older than a day: a rebuilt
/// program does not leave a second copy of every exemplar behind.
void pruneCache(const std::filesystem::path& dir, const std::vector<std::string>& current);

/// Runs fn(0..n-1) on up to hardware_concurrency threads (in this thread when n < 2). fn must
/// not throw.
void parallelFor(std::size_t n, const std::function<void(std::size_t)>& fn);

}  // namespace realbrush::runtime::detail
