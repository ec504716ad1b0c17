// The studio's Batch view: extract every exemplar of a medium (or all media) in the
// background, through annotate::extractLibrary (the `rb-annotate extract` code path), with
// its progress, and the failed and suspect ones listed first, each a double click away
// from its exemplar in Annotate.
#pragma once

#include <cstdint>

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
  bool busy() const { return busy_; }
  QTreeWidget* results() const { return results_; }
  QProgressBar* progress() const { return progress_; }
  QString statusText() const;

 signals:
  void finished(int extracted, int suspect, int failed);
  void openExemplar(std::int64_t id);

 private:
  void addOutcome(std::int64_t id, const QString& medium, const QString& name, int state, const QString& reason);
  void applyFilter();
  QString file_;
  bool busy_ = false;
  int extracted_ = 0, suspect_ = 0, failed_ = 0;
  QThreadPool pool_;
  QComboBox* medium_ = nullptr;
  QPushButton* run_ = nullptr;
  QCheckBox* problems_only_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* status_ = nullptr;
  QTreeWidget* results_ = nullptr;
};

}  // namespace realbrush::studio
