// The studio's Split view: a sheet photo's proposed exemplars, found by capture's own split
// (capture::splitCapture, run on a worker inside a transaction that is rolled back, so the
// proposals are exactly what Accept stores), drawn over the photo as their masks, with what
// was left out (red boxes, the reason in the tooltip). A click drops a proposal or takes it
// back; Accept runs the split again for real and removes the dropped ones, in one
// transaction, with the role chosen for the sheet; then Annotate shows the new exemplars.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <QImage>
#include <QThreadPool>
#include <QWidget>

#include <opencv2/core/mat.hpp>

class QComboBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QPushButton;

namespace realbrush::studio {

class Filmstrip;

/// One proposal as shown: its region (capture px), mask (region size) and whether it is dropped.
struct Proposal {
  cv::Rect region;
  cv::Mat mask;
  std::string name;
  bool dropped = false;
};

class SplitCanvas : public QWidget {
  Q_OBJECT
 public:
  explicit SplitCanvas(QWidget* parent = nullptr);
  void setSheet(const QImage& photo, std::vector<Proposal> proposals, std::vector<std::pair<cv::Rect, QString>> left_out);
  void clear();
  const std::vector<Proposal>& proposals() const { return proposals_; }
  /// Widget px of a capture px under the current fit.
  QPointF toWidget(cv::Point2f p) const;
  int proposalAt(QPointF widget_px) const;
  void toggle(int i);

 signals:
  void changed();

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent* e) override;
  bool event(QEvent* e) override;  // tooltips: a left-out box's reason

 private:
  void rebuildTints();
  double scale() const;
  QPointF origin() const;
  QImage photo_;
  std::vector<Proposal> proposals_;
  std::vector<QImage> tints_;
  std::vector<std::pair<cv::Rect, QString>> left_out_;
};

class SplitView : public QWidget {
  Q_OBJECT

 public:
  explicit SplitView(QWidget* parent = nullptr);
  ~SplitView() override;
  void setLibrary(const QString& file);
  bool selectMedium(const QString& name);
  /// Proposals for a stored capture (a worker; analysed() when shown).
  void analyse(std::int64_t capture_id);
  bool busy() const { return busy_; }
  SplitCanvas* canvas() const { return canvas_; }
  QListWidget* filmstrip() const { return strip_; }
  QString statusText() const;
  /// Stores the kept proposals as exemplars of the chosen role (a worker; accepted()).
  void accept();
  void setRole(const QString& role);  ///< "shape", "smear", "smudge"
  void setPrefix(const QString& prefix);

 signals:
  void analysed(int proposals);
  void accepted(const std::vector<std::int64_t>& exemplar_ids);

 private:
  void updateStatus();
  QString file_;
  std::optional<std::int64_t> capture_;
  bool busy_ = false;
  std::uint64_t generation_ = 0;
  QThreadPool pool_;
  QComboBox* medium_ = nullptr;
  QComboBox* role_ = nullptr;
  QLineEdit* prefix_ = nullptr;
  QPushButton* accept_button_ = nullptr;
  QLabel* status_ = nullptr;
  SplitCanvas* canvas_ = nullptr;
  QListWidget* strip_ = nullptr;
  Filmstrip* film_ = nullptr;
};

}  // namespace realbrush::studio
