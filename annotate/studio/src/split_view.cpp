#include "media_box.hpp"
#include "realbrush/studio/split_view.hpp"

#include <algorithm>
#include <cmath>

#include <QComboBox>
#include <QHBoxLayout>
#include <QHelpEvent>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMouseEvent>
#include <QPainter>
#include <QPushButton>
#include <QToolTip>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include <opencv2/imgproc.hpp>

#include "realbrush/capture/calibration.hpp"
#include "realbrush/capture/split.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/studio/import_view.hpp"

namespace realbrush::studio {

namespace {
QString q(const std::string& s) { return QString::fromStdString(s); }

QImage toImage(const cv::Mat& m) {
  cv::Mat c = m;
  if (c.depth() == CV_16U) c.convertTo(c, CV_8U, 1.0 / 257.0);
  if (c.channels() == 1) cv::cvtColor(c, c, cv::COLOR_GRAY2BGR);
  if (c.channels() == 4) cv::cvtColor(c, c, cv::COLOR_BGRA2BGR);
  return QImage(c.data, c.cols, c.rows, static_cast<qsizetype>(c.step), QImage::Format_BGR888).copy();
}

const QColor kKept(0, 200, 90), kDropped(150, 150, 150);

struct Analysis {
  std::uint64_t generation = 0;
  QImage photo;
  cv::Mat sheet;
  int polarity = 0;
  std::vector<Proposal> proposals;
  std::vector<std::pair<cv::Rect, QString>> left_out;
  QString error;
};
struct Rollback {};

QString roleName(db::Role r) { return q(db::toString(r)); }

/// The separate ink marks under p's mask, as capture's sheet analysis finds them on the same
/// photo with its gap spanning off (merge distance 0): the split's own masks span dry-brush
/// gaps. Empty when that finds fewer than two.
std::vector<Proposal> splitByInk(const Proposal& p, const cv::Mat& sheet, int polarity) {
  if (sheet.empty() || (p.region & cv::Rect(0, 0, sheet.cols, sheet.rows)) != p.region) return {};
  // On the proposal's part of the photo with as much paper again around it (the paper level
  // is a percentile of what is analysed), at the sheet's scale; ink outside the mask ignored.
  const int margin = std::max(p.region.width, p.region.height) / 2;
  const cv::Rect crop = cv::Rect(p.region.x - margin, p.region.y - margin, p.region.width + 2 * margin,
                                 p.region.height + 2 * margin) & cv::Rect(0, 0, sheet.cols, sheet.rows);
  capture::SplitParams sp;
  const double sheet_scale = std::max(1.0, std::min(sheet.cols, sheet.rows) / double(sp.reference_side_px));
  sp.reference_side_px = std::max(1, int(std::lround(std::min(crop.width, crop.height) / sheet_scale)));
  sp.merge_px = 0;
  sp.gap_width_fraction = 0;
  sp.find_grid = false;
  sp.polarity = static_cast<capture::Polarity>(polarity);
  cv::Mat ignore(crop.size(), CV_8UC1, cv::Scalar(255));
  ignore(p.region - crop.tl()).setTo(0, p.mask);
  capture::SheetAnalysis a = capture::analyseSheet(sheet(crop), sp, ignore);
  for (auto& st : a.strokes) st.region += crop.tl();
  if (a.strokes.size() < 2) return {};
  std::vector<Proposal> out;
  for (std::size_t i = 0; i < a.strokes.size(); ++i) {
    const auto& s = a.strokes[i];
    const cv::Rect r = s.region & p.region;
    if (r.empty()) continue;
    Proposal piece;
    piece.region = r;
    cv::bitwise_and(s.mask(r - s.region.tl()), p.mask(r - p.region.tl()), piece.mask);
    piece.name = p.name + static_cast<char>('a' + std::min<std::size_t>(out.size(), 25));
    piece.sources = p.sources;
    piece.reshaped = true;
    piece.role = p.role;
    out.push_back(std::move(piece));
  }
  if (out.size() < 2) return {};
  // The marks found are seeds: every pixel of p's mask goes to the nearest one, so the ink
  // that analysis left out (a dry stroke's small fragments, the span over a gap) is in a
  // piece and nothing of p is lost.
  const cv::Rect inside(0, 0, p.mask.cols, p.mask.rows);
  std::vector<cv::Mat> dist(out.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    cv::Mat seed(p.mask.size(), CV_8UC1, cv::Scalar(255));
    seed(out[k].region - p.region.tl()).setTo(0, out[k].mask);
    cv::distanceTransform(seed, dist[k], cv::DIST_L2, 3);
  }
  cv::Mat owner(p.mask.size(), CV_8UC1, cv::Scalar(255));
  for (int y = 0; y < p.mask.rows; ++y)
    for (int x = 0; x < p.mask.cols; ++x) {
      if (!p.mask.at<uchar>(y, x)) continue;
      std::size_t best = 0;
      for (std::size_t k = 1; k < out.size(); ++k)
        if (dist[k].at<float>(y, x) < dist[best].at<float>(y, x)) best = k;
      owner.at<uchar>(y, x) = static_cast<uchar>(best);
    }
  const cv::Rect ink = cv::boundingRect(p.mask);
  const int pad = std::max(0, std::min({ink.x, ink.y, p.mask.cols - ink.br().x, p.mask.rows - ink.br().y}));
  std::vector<Proposal> parts;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const cv::Mat mine = owner == static_cast<int>(k);
    const cv::Rect b = cv::boundingRect(mine);
    if (b.empty()) continue;
    const cv::Rect local = cv::Rect(b.x - pad, b.y - pad, b.width + 2 * pad, b.height + 2 * pad) & inside;
    Proposal piece = out[k];
    piece.name = p.name + static_cast<char>('a' + std::min<std::size_t>(parts.size(), 25));
    piece.region = local + p.region.tl();
    piece.mask = mine(local).clone();
    parts.push_back(std::move(piece));
  }
  if (parts.size() < 2) return {};
  return parts;
}
}  // namespace

// --- merge and split ------------------------------------------------------------------------

Proposal mergeProposals(const std::vector<Proposal>& parts) {
  if (parts.empty()) return {};
  cv::Rect region = parts.front().region;
  for (const auto& p : parts) region |= p.region;
  Proposal out;
  out.region = region;
  out.name = parts.front().name;
  out.role = parts.front().role;
  out.reshaped = parts.size() > 1 || parts.front().reshaped;
  out.mask = cv::Mat::zeros(region.size(), CV_8UC1);
  for (const auto& p : parts) {
    cv::Mat dst = out.mask(p.region - region.tl());
    cv::bitwise_or(dst, p.mask, dst);
    for (int s : p.sources)
      if (std::find(out.sources.begin(), out.sources.end(), s) == out.sources.end()) out.sources.push_back(s);
  }
  return out;
}

std::vector<Proposal> splitProposal(const Proposal& p) {
  cv::Mat labels, stats, centroids;
  const int n = p.mask.empty() ? 0 : cv::connectedComponentsWithStats(p.mask, labels, stats, centroids, 8, CV_32S) - 1;
  if (n < 2) return {p};
  int largest = 0;
  for (int k = 1; k <= n; ++k) largest = std::max(largest, stats.at<int>(k, cv::CC_STAT_AREA));
  // Each mark's owner: itself when big enough, else the nearest big one (by centroid).
  std::vector<int> big, owner(n + 1, 0);
  for (int k = 1; k <= n; ++k)
    if (stats.at<int>(k, cv::CC_STAT_AREA) * 50 >= largest) big.push_back(k), owner[k] = k;
  if (big.size() < 2) return {p};
  for (int k = 1; k <= n; ++k) {
    if (owner[k]) continue;
    double best = 1e30;
    for (int b : big) {
      const double dx = centroids.at<double>(k, 0) - centroids.at<double>(b, 0);
      const double dy = centroids.at<double>(k, 1) - centroids.at<double>(b, 1);
      if (dx * dx + dy * dy < best) best = dx * dx + dy * dy, owner[k] = b;
    }
  }
  // The margin the split left around the marks, kept around each piece.
  const cv::Rect ink = cv::boundingRect(p.mask);
  const int margin = std::max(0, std::min({ink.x, ink.y, p.mask.cols - ink.br().x, p.mask.rows - ink.br().y}));
  const cv::Rect inside(0, 0, p.mask.cols, p.mask.rows);
  std::vector<Proposal> out;
  for (std::size_t i = 0; i < big.size(); ++i) {
    cv::Mat mine = cv::Mat::zeros(p.mask.size(), CV_8UC1);
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      uchar* m = mine.ptr<uchar>(y);
      for (int x = 0; x < labels.cols; ++x)
        if (l[x] > 0 && owner[l[x]] == big[i]) m[x] = 255;
    }
    const cv::Rect b = cv::boundingRect(mine);
    const cv::Rect local = cv::Rect(b.x - margin, b.y - margin, b.width + 2 * margin, b.height + 2 * margin) & inside;
    Proposal piece;
    piece.region = local + p.region.tl();
    piece.mask = mine(local).clone();
    piece.name = p.name + static_cast<char>('a' + std::min<std::size_t>(i, 25));
    piece.sources = p.sources;
    piece.reshaped = true;
    piece.role = p.role;
    out.push_back(std::move(piece));
  }
  return out;
}

// --- canvas ---------------------------------------------------------------------------------

SplitCanvas::SplitCanvas(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("splitCanvas"));
  setMinimumSize(400, 300);
  setMouseTracking(true);
}

void SplitCanvas::setSheet(const QImage& photo, std::vector<Proposal> proposals,
                           std::vector<std::pair<cv::Rect, QString>> left_out) {
  photo_ = photo;
  proposals_ = std::move(proposals);
  left_out_ = std::move(left_out);
  rebuildTints();
  update();
}

void SplitCanvas::clear() { setSheet(QImage(), {}, {}); }

void SplitCanvas::rebuildTints() {
  tints_.clear();
  for (const auto& p : proposals_) {
    QImage t(p.mask.cols, p.mask.rows, QImage::Format_ARGB32_Premultiplied);
    t.fill(Qt::transparent);
    const QColor c = p.dropped ? kDropped : kKept;
    const QRgb v = qPremultiply(qRgba(c.red(), c.green(), c.blue(), p.dropped ? 150 : 110));
    for (int y = 0; y < p.mask.rows; ++y) {
      const uchar* m = p.mask.ptr<uchar>(y);
      auto* out = reinterpret_cast<QRgb*>(t.scanLine(y));
      for (int x = 0; x < p.mask.cols; ++x)
        if (m[x]) out[x] = v;
    }
    tints_.push_back(std::move(t));
  }
}

double SplitCanvas::scale() const {
  if (photo_.isNull()) return 1;
  return std::min(double(width()) / photo_.width(), double(height()) / photo_.height());
}

QPointF SplitCanvas::origin() const {
  const double s = scale();
  return {(width() - photo_.width() * s) / 2, (height() - photo_.height() * s) / 2};
}

QPointF SplitCanvas::toWidget(cv::Point2f p) const { return origin() + QPointF(p.x, p.y) * scale(); }

int SplitCanvas::proposalAt(QPointF w) const {
  const QPointF c = (w - origin()) / scale();
  const cv::Point pt(int(c.x()), int(c.y()));
  // On a mask pixel first; else the smallest region around the point.
  int best = -1;
  long best_area = -1;
  for (int i = 0; i < int(proposals_.size()); ++i) {
    const auto& p = proposals_[i];
    if (!p.region.contains(pt)) continue;
    const cv::Point l = pt - p.region.tl();
    if (!p.mask.empty() && l.x < p.mask.cols && l.y < p.mask.rows && p.mask.at<uchar>(l)) return i;
    const long a = long(p.region.area());
    if (best < 0 || a < best_area) best = i, best_area = a;
  }
  return best;
}

void SplitCanvas::toggle(int i) {
  if (i < 0 || i >= int(proposals_.size())) return;
  proposals_[i].dropped = !proposals_[i].dropped;
  rebuildTints();
  update();
  emit changed();
}

void SplitCanvas::toggleSelected(int i) {
  if (i < 0 || i >= int(proposals_.size())) return;
  proposals_[i].selected = !proposals_[i].selected;
  update();
  emit changed();
}

std::vector<int> SplitCanvas::selected() const {
  std::vector<int> out;
  for (int i = 0; i < int(proposals_.size()); ++i)
    if (proposals_[i].selected) out.push_back(i);
  return out;
}

void SplitCanvas::setProposals(std::vector<Proposal> proposals) {
  proposals_ = std::move(proposals);
  rebuildTints();
  update();
  emit changed();
}

void SplitCanvas::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), QColor(48, 48, 52));
  if (photo_.isNull()) {
    p.setPen(QColor(220, 220, 220));
    p.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap,
               tr("Choose a sheet photo below: its proposed exemplars are drawn over it."));
    return;
  }
  const double s = scale();
  const QPointF o = origin();
  p.setRenderHint(QPainter::SmoothPixmapTransform);
  p.drawImage(QRectF(o, QSizeF(photo_.width() * s, photo_.height() * s)), photo_);
  QFont f = p.font();
  f.setBold(true);
  p.setFont(f);
  for (std::size_t i = 0; i < proposals_.size(); ++i) {
    const auto& pr = proposals_[i];
    const QRectF r(o + QPointF(pr.region.x, pr.region.y) * s, QSizeF(pr.region.width * s, pr.region.height * s));
    p.drawImage(r, tints_[i]);
    if (pr.selected) p.setPen(QPen(QColor(255, 210, 0), 3));
    else p.setPen(QPen(pr.dropped ? kDropped : kKept, 1, pr.dropped ? Qt::DashLine : Qt::SolidLine));
    p.drawRect(r);
    QString label = q(pr.name);
    if (pr.role) label += QStringLiteral(" [%1]").arg(roleName(*pr.role));
    if (pr.dropped) label = tr("%1 (dropped)").arg(label);
    p.setPen(Qt::black);
    p.drawText(r.topLeft() + QPointF(3, -3), label);
    p.setPen(pr.dropped ? QColor(200, 200, 200) : QColor(120, 255, 160));
    p.drawText(r.topLeft() + QPointF(2, -4), label);
  }
  p.setPen(QPen(QColor(230, 40, 40), 1, Qt::DotLine));
  for (const auto& [box, why] : left_out_)
    p.drawRect(QRectF(o + QPointF(box.x, box.y) * s, QSizeF(box.width * s, box.height * s)));
}

void SplitCanvas::mousePressEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton) return;
  if (e->modifiers() & (Qt::ControlModifier | Qt::ShiftModifier)) toggleSelected(proposalAt(e->position()));
  else toggle(proposalAt(e->position()));
}

bool SplitCanvas::event(QEvent* e) {
  if (e->type() == QEvent::ToolTip && !photo_.isNull()) {
    auto* h = static_cast<QHelpEvent*>(e);
    const QPointF c = (QPointF(h->pos()) - origin()) / scale();
    const int i = proposalAt(h->pos());
    QString tip;
    if (i >= 0)
      tip = tr("%1: click to %2, Ctrl+click to select (Merge, Split, role)")
                .arg(q(proposals_[i].name), proposals_[i].dropped ? tr("take it back") : tr("drop it"));
    else
      for (const auto& [box, why] : left_out_)
        if (box.contains(cv::Point(int(c.x()), int(c.y())))) tip = tr("left out: %1").arg(why);
    if (tip.isEmpty()) QToolTip::hideText();
    else QToolTip::showText(h->globalPos(), tip, this);
    return true;
  }
  return QWidget::event(e);
}

// --- view -----------------------------------------------------------------------------------

SplitView::SplitView(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("splitView"));
  pool_.setMaxThreadCount(1);
  auto* l = new QVBoxLayout(this);
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel(tr("Medium:")));
  medium_ = new QComboBox;
  medium_->setMinimumContentsLength(12);
  connect(medium_, &QComboBox::currentIndexChanged, this, [this] {
    film_->show(file_, detail::chosenMedium(medium_));
  });
  row->addWidget(medium_);
  row->addSpacing(12);
  row->addWidget(new QLabel(tr("Exemplars of role:")));
  role_ = new QComboBox;
  role_->setObjectName(QStringLiteral("splitRole"));
  role_->addItems({QStringLiteral("shape"), QStringLiteral("smear"), QStringLiteral("smudge")});
  role_->setToolTip(tr("The role every exemplar of this sheet gets (a sheet of smear pairs: smear)"));
  row->addWidget(role_);
  row->addWidget(new QLabel(tr("Names:")));
  prefix_ = new QLineEdit;
  prefix_->setObjectName(QStringLiteral("splitPrefix"));
  prefix_->setPlaceholderText(tr("prefix (NAME-01, NAME-02...)"));
  row->addWidget(prefix_);
  accept_button_ = new QPushButton(tr("Accept: make the exemplars"));
  accept_button_->setObjectName(QStringLiteral("splitAccept"));
  connect(accept_button_, &QPushButton::clicked, this, &SplitView::accept);
  row->addWidget(accept_button_);
  row->addStretch(1);
  l->addLayout(row);
  auto* edit = new QHBoxLayout;
  edit->addWidget(new QLabel(tr("Ctrl+click proposals to select them:")));
  merge_button_ = new QPushButton(tr("Merge selected"));
  merge_button_->setObjectName(QStringLiteral("splitMerge"));
  merge_button_->setToolTip(tr("The selected proposals become one exemplar (the union of their masks)"));
  connect(merge_button_, &QPushButton::clicked, this, &SplitView::mergeSelected);
  edit->addWidget(merge_button_);
  split_button_ = new QPushButton(tr("Split into marks"));
  split_button_->setObjectName(QStringLiteral("splitPieces"));
  split_button_->setToolTip(tr("The selected proposal becomes one exemplar per connected mark"));
  connect(split_button_, &QPushButton::clicked, this, &SplitView::splitSelected);
  edit->addWidget(split_button_);
  edit->addSpacing(12);
  edit->addWidget(new QLabel(tr("Role of selected:")));
  proposal_role_ = new QComboBox;
  proposal_role_->setObjectName(QStringLiteral("splitProposalRole"));
  proposal_role_->addItems({QStringLiteral("shape"), QStringLiteral("smear"), QStringLiteral("smudge")});
  proposal_role_->setToolTip(tr("Sets the role of the selected proposals (the others keep the sheet's)"));
  connect(proposal_role_, &QComboBox::activated, this, [this] { setRoleOfSelected(proposal_role_->currentText()); });
  edit->addWidget(proposal_role_);
  edit->addStretch(1);
  l->addLayout(edit);
  status_ = new QLabel;
  status_->setWordWrap(true);
  status_->setMinimumHeight(2 * status_->fontMetrics().lineSpacing() + 4);  // a tall sheet's canvas squeezed it
  l->addWidget(status_);
  canvas_ = new SplitCanvas;
  connect(canvas_, &SplitCanvas::changed, this, &SplitView::updateStatus);
  l->addWidget(canvas_, 1);
  strip_ = new QListWidget;
  strip_->setObjectName(QStringLiteral("splitFilmstrip"));
  film_ = new Filmstrip(strip_, &pool_, this);
  connect(strip_, &QListWidget::currentItemChanged, this, [this](QListWidgetItem* it) {
    if (it) analyse(it->data(Qt::UserRole).toLongLong());
  });
  l->addWidget(strip_);
  setLibrary(QString());
}

SplitView::~SplitView() { pool_.waitForDone(); }

void SplitView::setLibrary(const QString& file) {
  file_ = file;
  if (const QString error = detail::fillMedia(medium_, file); !error.isEmpty()) status_->setText(error);
  film_->show(file_, detail::chosenMedium(medium_));
  updateStatus();
}

bool SplitView::selectMedium(const QString& name) { return detail::chooseMedium(medium_, name); }

void SplitView::setRole(const QString& role) { role_->setCurrentText(role); }
void SplitView::setPrefix(const QString& prefix) { prefix_->setText(prefix); }
QString SplitView::statusText() const { return status_->text(); }

void SplitView::updateStatus() {
  accept_button_->setEnabled(!busy_ && capture_ && !canvas_->proposals().empty());
  const std::size_t sel = canvas_->selected().size();
  merge_button_->setEnabled(!busy_ && sel >= 2);
  split_button_->setEnabled(!busy_ && sel == 1);
  proposal_role_->setEnabled(!busy_ && sel >= 1);
  if (busy_ || !capture_) return;
  int kept = 0;
  for (const auto& p : canvas_->proposals()) kept += !p.dropped;
  status_->setText(tr("%1 proposed, %2 kept (green; click one to drop it or take it back, Ctrl+click to select: %3 "
                      "selected); left out: red dotted boxes (hover for why). Accept stores the kept ones as "
                      "exemplars; Annotate then draws their spines (Suggest spine).")
                       .arg(canvas_->proposals().size())
                       .arg(kept)
                       .arg(sel));
}

bool SplitView::mergeSelected() {
  const std::vector<int> sel = canvas_->selected();
  if (busy_ || sel.size() < 2) {
    status_->setText(tr("Merge: select two or more proposals first (Ctrl+click)."));
    return false;
  }
  std::vector<Proposal> all = canvas_->proposals(), parts, rest;
  for (int i : sel) parts.push_back(all[i]);
  Proposal m = mergeProposals(parts);
  m.selected = false;
  for (int i = 0; i < int(all.size()); ++i) {
    if (i == sel.front()) rest.push_back(m);
    else if (std::find(sel.begin(), sel.end(), i) == sel.end()) rest.push_back(all[i]);
  }
  canvas_->setProposals(std::move(rest));
  return true;
}

bool SplitView::splitSelected() {
  const std::vector<int> sel = canvas_->selected();
  if (busy_ || sel.size() != 1) {
    status_->setText(tr("Split: select one proposal first (Ctrl+click)."));
    return false;
  }
  std::vector<Proposal> all = canvas_->proposals(), out;
  std::vector<Proposal> pieces;
  try {
    pieces = splitByInk(all[sel.front()], sheet_, polarity_);
  } catch (const std::exception&) {  // the connected marks of the mask, below
  }
  if (pieces.empty()) pieces = splitProposal(all[sel.front()]);
  if (pieces.size() < 2) {
    status_->setText(tr("Split: %1 is one connected mark; nothing to split.").arg(q(all[sel.front()].name)));
    return false;
  }
  // Names unique among the proposals shown (a piece of a piece: sheet-01ab).
  for (int i = 0; i < int(all.size()); ++i) {
    if (i != sel.front()) {
      out.push_back(all[i]);
      continue;
    }
    for (auto& p : pieces) {
      p.selected = false;
      out.push_back(p);
    }
  }
  canvas_->setProposals(std::move(out));
  return true;
}

bool SplitView::setRoleOfSelected(const QString& role) {
  std::vector<Proposal> all = canvas_->proposals();
  const std::vector<int> sel = canvas_->selected();
  if (busy_ || sel.empty()) return false;
  const db::Role r = db::roleFromString(role.toStdString());
  for (int i : sel) all[i].role = r;
  canvas_->setProposals(std::move(all));
  return true;
}

void SplitView::analyse(std::int64_t capture_id) {
  capture_ = capture_id;
  busy_ = true;
  const std::uint64_t gen = ++generation_;
  status_->setText(tr("Looking for strokes on the sheet..."));
  canvas_->clear();
  updateStatus();
  const std::string file = file_.toStdString();
  QString prefix = prefix_->text().trimmed();
  if (prefix.isEmpty()) prefix = tr("sheet%1").arg(capture_id);
  const std::string pre = prefix.toStdString();
  const db::Role role = db::roleFromString(role_->currentText().toStdString());
  QtConcurrent::run(&pool_, [file, capture_id, gen, pre, role] {
    auto a = std::make_shared<Analysis>();
    a->generation = gen;
    try {
      db::Library lib = db::Library::open(file);
      a->sheet = capture::calibratedCapture(lib, capture_id);
      a->photo = toImage(a->sheet);
      // Exactly what Accept will store: capture's split, rolled back.
      capture::SplitResult r;
      try {
        lib.transaction([&] {
          r = capture::splitCapture(lib, capture_id, role, pre);
          throw Rollback{};
        });
      } catch (const Rollback&) {
      }
      for (std::size_t i = 0; i < r.analysis.strokes.size(); ++i) {
        const auto& s = r.analysis.strokes[i];
        Proposal p;
        p.region = s.region;
        p.mask = s.mask;
        p.name = i < r.names.size() ? r.names[i] : pre + "-" + std::to_string(i + 1);
        p.sources = {static_cast<int>(i)};
        a->proposals.push_back(std::move(p));
      }
      for (const auto& lo : r.analysis.left_out) a->left_out.emplace_back(lo.box, q(lo.reason));
      a->polarity = static_cast<int>(r.analysis.polarity);
    } catch (const std::exception& e) {
      a->error = q(e.what());
    }
    return a;
  }).then(this, [this](const std::shared_ptr<Analysis>& a) {
    if (a->generation != generation_) return;
    busy_ = false;
    originals_ = static_cast<int>(a->proposals.size());
    sheet_ = a->sheet;
    polarity_ = a->polarity;
    canvas_->setSheet(a->photo, a->proposals, a->left_out);
    updateStatus();
    if (!a->error.isEmpty()) status_->setText(tr("Not split: %1").arg(a->error));
    emit analysed(static_cast<int>(a->proposals.size()));
  });
}

void SplitView::accept() {
  if (busy_ || !capture_) return;
  const std::vector<Proposal> shown = canvas_->proposals();
  const int originals = originals_;
  busy_ = true;
  updateStatus();
  status_->setText(tr("Storing the exemplars..."));
  const std::string file = file_.toStdString();
  const std::int64_t cid = *capture_;
  QString prefix = prefix_->text().trimmed();
  if (prefix.isEmpty()) prefix = tr("sheet%1").arg(cid);
  const std::string pre = prefix.toStdString();
  const db::Role role = db::roleFromString(role_->currentText().toStdString());
  QtConcurrent::run(&pool_, [file, cid, pre, role, shown, originals] {
    std::pair<std::vector<std::int64_t>, QString> out;
    try {
      db::Library lib = db::Library::open(file);
      // One transaction: the split, the drops and the edits commit together or not at all.
      lib.transaction([&] {
        const capture::SplitResult r = capture::splitCapture(lib, cid, role, pre);
        if (static_cast<int>(r.exemplar_ids.size()) != originals)
          throw std::runtime_error("the sheet's proposals changed since they were shown; choose it again");
        // A proposal as the split made it (one source, its mask, the sheet's role) keeps the
        // split's exemplar; a merged, split or re-roled one replaces its sources' exemplars by
        // one made from the first source's (its capture, annotation, split record) with the
        // proposal's region, mask, name and role.
        std::vector<bool> keep(r.exemplar_ids.size(), false);
        std::vector<std::optional<std::int64_t>> ids(shown.size());
        std::vector<std::pair<std::size_t, db::Exemplar>> added;
        for (std::size_t i = 0; i < shown.size(); ++i) {
          const Proposal& p = shown[i];
          if (p.dropped) continue;
          if (p.sources.empty()) throw std::runtime_error(p.name + ": a proposal without a source");
          for (int src : p.sources)
            if (src < 0 || src >= originals) throw std::runtime_error(p.name + ": its source is not on the sheet");
          const db::Role want = p.role.value_or(role);
          if (p.sources.size() == 1 && !p.reshaped && want == role) {
            keep[p.sources.front()] = true;
            ids[i] = r.exemplar_ids[p.sources.front()];
            continue;
          }
          db::Exemplar e = lib.exemplar(r.exemplar_ids[p.sources.front()]);
          e.id = 0;
          e.name = p.name;
          e.role = want;
          e.annotation.region = p.region;
          e.annotation.mask = p.mask.clone();
          // Say in the split record what the studio did, and from which proposals.
          QJsonObject extra = QJsonDocument::fromJson(QByteArray::fromStdString(e.annotation.extra_json)).object();
          QJsonObject split = extra.value(QStringLiteral("split")).toObject();
          QJsonArray from;
          for (int src : p.sources) from.append(q(r.names[src]));
          split.insert(QStringLiteral("studio"), p.sources.size() > 1 ? QStringLiteral("merged")
                                                 : p.reshaped           ? QStringLiteral("split")
                                                                        : QStringLiteral("role"));
          split.insert(QStringLiteral("from"), from);
          if (p.reshaped) split.remove(QStringLiteral("pieces"));
          extra.insert(QStringLiteral("split"), split);
          e.annotation.extra_json = QJsonDocument(extra).toJson(QJsonDocument::Compact).toStdString();
          added.emplace_back(i, std::move(e));
        }
        for (std::size_t k = 0; k < r.exemplar_ids.size(); ++k)
          if (!keep[k]) lib.deleteExemplar(r.exemplar_ids[k]);
        for (auto& [i, e] : added) ids[i] = lib.addExemplar(e);  // after the deletes: names are free
        for (const auto& id : ids)
          if (id) out.first.push_back(*id);
      });
    } catch (const std::exception& e) {
      out.first.clear();
      out.second = q(e.what());
    }
    return out;
  }).then(this, [this](const std::pair<std::vector<std::int64_t>, QString>& r) {
    busy_ = false;
    updateStatus();
    if (!r.second.isEmpty()) {
      status_->setText(tr("Not stored: %1").arg(r.second));
      return;
    }
    status_->setText(tr("Stored %1 exemplars.").arg(r.first.size()));
    emit accepted(r.first);
  });
}

}  // namespace realbrush::studio
