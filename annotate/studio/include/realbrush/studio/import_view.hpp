// The studio's Import view: photo files and folders (chosen or dropped) into a medium of the
// open library through capture's import (capture::importFiles: header checked, duplicates
// skipped, EXIF kept), on a worker with its progress and each file's result. Below, the
// medium's photos as a filmstrip; the one chosen shows its EXIF and how it was taken.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include <QFutureWatcher>
#include <QStringList>
#include <QThreadPool>
#include <QWidget>

class QComboBox;
class QDragEnterEvent;
class QDropEvent;
class QLabel;
class QListWidget;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QTreeWidget;

namespace realbrush::studio {

struct FilmstripThumbs;

/// Fills a filmstrip (QListWidget in icon mode) with a medium's photos: items at once, their
/// thumbnails from a worker. Shared by the Import, Capture, Calibrate and Split views.
/// A filmstrip in a view that is not on screen (another tab of a shown window) is filled
/// when it is next shown, not at once: opening a library lists and decodes its photos for
/// the view in front only. Thumbnails are kept by the photo's SHA-256 (stored bytes are
/// never replaced), so the other views' filmstrips do not decode the same photos again.
class Filmstrip : public QObject {
  Q_OBJECT
 public:
  Filmstrip(QListWidget* list, QThreadPool* pool, QObject* parent = nullptr);
  void show(const QString& library, std::optional<std::int64_t> medium);
  bool loading() const;
  /// Photos decoded for thumbnails by every filmstrip since the process started.
  static int thumbnailsDecoded();

 protected:
  bool eventFilter(QObject* watched, QEvent* e) override;

 private:
  void fill();
  void onThumbs();
  QString library_;
  std::optional<std::int64_t> medium_;
  bool pending_ = false;
  QListWidget* list_;
  QThreadPool* pool_;
  std::uint64_t generation_ = 0;
  QFutureWatcher<std::shared_ptr<FilmstripThumbs>>* watch_ = nullptr;
};

class ImportView : public QWidget {
  Q_OBJECT

 public:
  explicit ImportView(QWidget* parent = nullptr);
  ~ImportView() override;

  void setLibrary(const QString& file);
  std::optional<std::int64_t> medium() const;
  bool selectMedium(const QString& name);
  bool busy() const { return busy_; }
  bool thumbnailsLoading() const;
  QTreeWidget* results() const { return results_; }
  QListWidget* filmstrip() const { return strip_; }
  QProgressBar* progress() const { return progress_; }
  QString exifText() const;
  QString statusText() const;

 public slots:
  /// Imports files and folders (folders: their photos, by name) into the chosen medium.
  void importPaths(const QStringList& paths);

 signals:
  void importFinished(int imported, int duplicates, int failed);

 protected:
  void dragEnterEvent(QDragEnterEvent* e) override;
  void dropEvent(QDropEvent* e) override;

 private:
  void onImported();
  void showCapture();

  QString file_;
  bool busy_ = false;
  QThreadPool pool_;
  QComboBox* medium_ = nullptr;
  QPushButton* files_button_ = nullptr;
  QPushButton* folder_button_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* status_ = nullptr;
  QTreeWidget* results_ = nullptr;
  QListWidget* strip_ = nullptr;
  Filmstrip* film_ = nullptr;
  QPlainTextEdit* exif_ = nullptr;
  QFutureWatcher<void>* watch_ = nullptr;
  int imported_ = 0, duplicates_ = 0, failed_ = 0;
};

}  // namespace realbrush::studio
