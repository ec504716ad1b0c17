// The studio's Library view: which library file is open, its media with their captures and
// exemplars counted by role and state, and the recently opened libraries (QSettings). New
// and Open are the window's (File menu); this view asks for them through signals.
#pragma once

#include <QStringList>
#include <QWidget>

class QLabel;
class QListWidget;
class QPushButton;
class QTreeWidget;

namespace realbrush::studio {

class LibraryView : public QWidget {
  Q_OBJECT

 public:
  explicit LibraryView(QWidget* parent = nullptr);

  /// Reads the library's media (its own read-only connection); empty: none open.
  void setLibrary(const QString& file);
  QTreeWidget* mediaTree() const { return media_; }
  QListWidget* recentList() const { return recent_; }
  QString summary() const;

  /// The recently opened libraries, newest first (QSettings "recentLibraries", at most 10,
  /// files that are gone left out).
  static QStringList recentLibraries();
  static void addRecent(const QString& file);
  void refreshRecent();

 signals:
  void newRequested();
  void openRequested(const QString& file);  ///< empty: ask for a file
  void newMediumRequested();

 private:
  QLabel* file_ = nullptr;
  QTreeWidget* media_ = nullptr;
  QListWidget* recent_ = nullptr;
  QPushButton* new_medium_ = nullptr;
};

}  // namespace realbrush::studio
