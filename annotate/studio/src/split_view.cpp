#include "media_box.hpp"
#include "realbrush/studio/split_view.hpp"

#include <algorithm>

#include <QComboBox>
#include <QHBoxLayout>
#include <QHelpEvent>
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
  std::vector<Proposal> proposals;
  std::vector<std::pair<cv::Rect, QString>> left_out;
  QString error;
};
struct Rollback {};
}  // namespace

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
    p.setPen(QPen(pr.dropped ? kDropped : kKept, 1, pr.dropped ? Qt::DashLine : Qt::SolidLine));
    p.drawRect(r);
    const QString label = pr.dropped ? tr("%1 (dropped)").arg(q(pr.name)) : q(pr.name);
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
  if (e->button() == Qt::LeftButton) toggle(proposalAt(e->position()));
}

bool SplitCanvas::event(QEvent* e) {
  if (e->type() == QEvent::ToolTip && !photo_.isNull()) {
    auto* h = static_cast<QHelpEvent*>(e);
    const QPointF c = (QPointF(h->pos()) - origin()) / scale();
    const int i = proposalAt(h->pos());
    QString tip;
    if (i >= 0) tip = tr("%1: click to %2").arg(q(proposals_[i].name), proposals_[i].dropped ? tr("take it back") : tr("drop it"));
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
  status_ = new QLabel;
  status_->setWordWrap(true);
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
  if (busy_ || !capture_) return;
  int kept = 0;
  for (const auto& p : canvas_->proposals()) kept += !p.dropped;
  status_->setText(tr("%1 proposed, %2 kept (green; click one to drop it or take it back); left out: red dotted boxes "
                      "(hover for why). Accept stores the kept ones as exemplars; Annotate then draws their spines "
                      "(Suggest spine).")
                       .arg(canvas_->proposals().size())
                       .arg(kept));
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
      a->photo = toImage(capture::calibratedCapture(lib, capture_id));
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
        a->proposals.push_back(std::move(p));
      }
      for (const auto& lo : r.analysis.left_out) a->left_out.emplace_back(lo.box, q(lo.reason));
    } catch (const std::exception& e) {
      a->error = q(e.what());
    }
    return a;
  }).then(this, [this](const std::shared_ptr<Analysis>& a) {
    if (a->generation != generation_) return;
    busy_ = false;
    canvas_->setSheet(a->photo, a->proposals, a->left_out);
    updateStatus();
    if (!a->error.isEmpty()) status_->setText(tr("Not split: %1").arg(a->error));
    emit analysed(static_cast<int>(a->proposals.size()));
  });
}

void SplitView::accept() {
  if (busy_ || !capture_) return;
  std::vector<bool> dropped;
  for (const auto& p : canvas_->proposals()) dropped.push_back(p.dropped);
  busy_ = true;
  updateStatus();
  status_->setText(tr("Storing the exemplars..."));
  const std::string file = file_.toStdString();
  const std::int64_t cid = *capture_;
  QString prefix = prefix_->text().trimmed();
  if (prefix.isEmpty()) prefix = tr("sheet%1").arg(cid);
  const std::string pre = prefix.toStdString();
  const db::Role role = db::roleFromString(role_->currentText().toStdString());
  QtConcurrent::run(&pool_, [file, cid, pre, role, dropped] {
    std::pair<std::vector<std::int64_t>, QString> out;
    try {
      db::Library lib = db::Library::open(file);
      // One transaction: the split and the drops commit together or not at all.
      lib.transaction([&] {
        const capture::SplitResult r = capture::splitCapture(lib, cid, role, pre);
        if (r.exemplar_ids.size() != dropped.size())
          throw std::runtime_error("the sheet's proposals changed since they were shown; choose it again");
        for (std::size_t i = 0; i < r.exemplar_ids.size(); ++i) {
          if (dropped[i]) lib.deleteExemplar(r.exemplar_ids[i]);
          else out.first.push_back(r.exemplar_ids[i]);
        }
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
