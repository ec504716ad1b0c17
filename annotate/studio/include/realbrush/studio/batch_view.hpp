// The studio's Batch view: extract every exemplar of a medium (or all media) in the
// background, through annotate::extractLibrary (the `rb-annotate extract` code path), with
// its progress, and the failed and suspect ones listed first, each a double click away
// from its exemplar in Annotate. Cancel stops it between exemplars: the one being extracted
// is finished and stored (its own transaction), the rest are left as they were and listed
// as not extracted.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include <QThreadPool>
#include <QWidget>

class QCheckBox;
class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QTreeWidget;
class QTreeWidgetItem;

namespace realbrush::studio {

class BatchView : public QWidget {
  Q_OBJECT

 public:
  explicit BatchView(QWidget* parent = nullptr);
  ~BatchView() override;
  void setLibrary(const QString& file);
  /// Empty: every medium.
  bool selectMedium(const QString& name);
  /// Extracts on a worker (finished()).
  void extractAll();
  /// Stops the running batch after the exemplar being extracted (finished() follows).
  void cancel();
  bool busy() const { return busy_; }
  /// Exemplars of the last batch left as they were (cancelled before them).
  int notDone() const { return not_done_; }
  QPushButton* cancelButton() const { return cancel_; }
  QTreeWidget* results() const { return results_; }
  QProgressBar* progress() const { return progress_; }
  QString statusText() const;

 signals:
  void finished(int extracted, int suspect, int failed);
  void openExemplar(std::int64_t id);
  /// One exemplar finished (extracted, suspect or failed): done of total.
  void exemplarFinished(int done, int total);

 private:
  void setOutcome(std::int64_t id, int state, const QString& reason);
  void applyFilter();
  QString file_;
  bool busy_ = false;
  int extracted_ = 0, suspect_ = 0, failed_ = 0, not_done_ = 0;
  std::shared_ptr<std::atomic<bool>> stop_;
  QThreadPool pool_;
  QComboBox* medium_ = nullptr;
  QPushButton* run_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QCheckBox* problems_only_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* status_ = nullptr;
  QTreeWidget* results_ = nullptr;
};

}  // namespace realbrush::studio
