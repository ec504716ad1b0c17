// Autosave for rb-paint-app: nothing lost to a crash or a kill. Every running window owns a
// folder under the autosave root (QStandardPaths AppDataLocation/autosave), held by a lock
// file. An autosave is the session's stroke script plus the rendered canvas (PNG), written as
// a pair: the PNG first under a new name, then the script naming it, each to a temporary
// file renamed over the old one. The script's rename is the commit: a kill at any moment
// leaves the last complete pair. A clean exit removes the folder; a folder whose lock's
// process is gone is a crashed session, offered for recovery on the next start.
#pragma once

#include <vector>

#include <QDateTime>
#include <QString>

class QLockFile;

namespace realbrush::app {

class PaintSession;

struct CrashedSession {
  QString dir;        ///< the dead window's autosave folder
  QString script;     ///< its session.json (an rb-paint script)
  QString png;        ///< the canvas as rendered at that autosave
  QString library;    ///< the library it was painted with ("library" key), may be empty
  int strokes = 0;    ///< paint and smudge strokes in it
  QDateTime saved_at;
};

class Autosave {
 public:
  /// Creates and locks a folder of its own under `root` (created too). Throws
  /// std::runtime_error naming the folder when it cannot.
  explicit Autosave(const QString& root);
  /// A clean exit: the folder and everything in it go.
  ~Autosave();
  Autosave(const Autosave&) = delete;
  Autosave& operator=(const Autosave&) = delete;

  /// Writes the session (script + canvas PNG) as described above. Throws std::runtime_error
  /// naming the file on a failed write; the previous autosave then stays.
  void write(const PaintSession& session);
  const QString& dir() const { return dir_; }
  const QString& root() const { return root_; }
  int writes() const { return writes_; }

  /// Autosaves under `root` whose window is gone (its lock is stale) and which hold a
  /// complete autosave, newest first. Folders of dead windows without one are removed.
  static std::vector<CrashedSession> findCrashed(const QString& root);
  /// Removes a crashed session's folder (after recovering it, or when the user discards it).
  static void discard(const QString& dir);
  /// Where autosaves go by default.
  static QString defaultRoot();

 private:
  QString root_, dir_;
  QLockFile* lock_ = nullptr;
  int writes_ = 0;
};

}  // namespace realbrush::app
