// The studio's Split view: a sheet photo's proposed exemplars, found by capture's own split
// (capture::splitCapture, run on a worker inside a transaction that is rolled back, so the
// proposals are exactly what Accept stores), drawn over the photo as their masks, with what
// was left out (red boxes, the reason in the tooltip). A click drops a proposal or takes it
// back; Ctrl+click selects proposals: Merge makes the selected ones one exemplar (the union
// of their masks), Split makes one proposal one exemplar per connected mark, and a role
// (shape, smear pair, smudge pair) can be set per proposal. Accept runs the split again for
// real and, in one transaction, removes the dropped ones and replaces the merged, split or
// re-roled ones by their edited exemplars; then Annotate shows the new exemplars.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <QImage>
#include <QThreadPool>
#include <QWidget>

#include <opencv2/core/mat.hpp>

#include "realbrush/db/records.hpp"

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
  bool selected = false;
  /// Indices of capture::splitCapture's proposals it is made of (one, unless merged).
  std::vector<int> sources;
  /// Merged or split: its mask is not the split's own.
  bool reshaped = false;
  /// Its role when set per proposal; unset: the role chosen for the sheet.
  std::optional<db::Role> role;
};

/// One proposal from several (at least two): region the union of theirs, mask the union of
/// their masks, the first one's name and role, all their sources.
Proposal mergeProposals(const std::vector<Proposal>& parts);
/// One proposal per connected mark (8-connected) of p's mask (the Split button first asks
/// capture::analyseSheet for the separate ink marks under p's mask, with no gap spanning:
/// the split's masks span dry-brush gaps, so a broken stroke is one component); marks under 2% of the largest
/// (specks, loose bristle ends) join the nearest larger one. Each region is its marks'
/// bounding box with p's margin around it, inside p's region. Names p.name + "a", "b", ...
/// A single mark gives {p} back.
std::vector<Proposal> splitProposal(const Proposal& p);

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
  /// Ctrl+click: selects or deselects a proposal (Merge, Split, role).
  void toggleSelected(int i);
  std::vector<int> selected() const;
  /// Replaces the proposals (the photo and what was left out stay).
  void setProposals(std::vector<Proposal> proposals);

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
  /// The selected proposals (two or more) become one. false (said in the status) otherwise.
  bool mergeSelected();
  /// The selected proposal (one) becomes one per connected mark.
  bool splitSelected();
  /// Sets the role of the selected proposals ("shape", "smear", "smudge").
  bool setRoleOfSelected(const QString& role);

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
  QPushButton* merge_button_ = nullptr;
  QPushButton* split_button_ = nullptr;
  QComboBox* proposal_role_ = nullptr;
  int originals_ = 0;  ///< proposals capture::splitCapture gave (what Accept checks against)
  cv::Mat sheet_;      ///< the calibrated photo the proposals were found on
  int polarity_ = 0;   ///< capture::Polarity the split used
  QLabel* status_ = nullptr;
  SplitCanvas* canvas_ = nullptr;
  QListWidget* strip_ = nullptr;
  Filmstrip* film_ = nullptr;
};

}  // namespace realbrush::studio
