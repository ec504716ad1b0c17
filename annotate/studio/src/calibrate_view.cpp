#include "media_box.hpp"
#include "realbrush/studio/calibrate_view.hpp"

#include <algorithm>

#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QListWidget>
#include <QPixmap>
#include <QPushButton>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include <opencv2/imgproc.hpp>

#include "realbrush/capture/calibration.hpp"
#include "realbrush/capture/import.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/studio/import_view.hpp"

namespace realbrush::studio {

namespace {
QString q(const std::string& s) { return QString::fromStdString(s); }

QImage toImage(const cv::Mat& m, int max_side = 900) {
  if (m.empty()) return {};
  cv::Mat c = m;
  if (c.depth() == CV_16U) c.convertTo(c, CV_8U, 1.0 / 257.0);
  else if (c.depth() != CV_8U) c.convertTo(c, CV_8U);
  if (c.channels() == 1) cv::cvtColor(c, c, cv::COLOR_GRAY2BGR);
  if (c.channels() == 4) cv::cvtColor(c, c, cv::COLOR_BGRA2BGR);
  const double f = std::min(1.0, double(max_side) / std::max(c.cols, c.rows));
  if (f < 1.0) cv::resize(c, c, cv::Size(), f, f, cv::INTER_AREA);
  return QImage(c.data, c.cols, c.rows, static_cast<qsizetype>(c.step), QImage::Format_BGR888).copy();
}

void showIn(QLabel* l, const QImage& img, const QString& empty) {
  if (img.isNull()) {
    l->setPixmap(QPixmap());
    l->setText(empty);
  } else {
    l->setPixmap(QPixmap::fromImage(img).scaled(l->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
  }
}

QLabel* pane(const QString& text) {
  auto* l = new QLabel(text);
  l->setAlignment(Qt::AlignCenter);
  l->setWordWrap(true);
  l->setMinimumSize(260, 260);
  l->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Ignored);
  l->setStyleSheet(QStringLiteral("background: #303034; color: #dddddd"));
  return l;
}
}  // namespace

struct CalibrationPreview {
  db::Calibration calibration;
  QImage flat, before, after;
  QString error;
};

CalibrateView::CalibrateView(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("calibrateView"));
  pool_.setMaxThreadCount(1);
  auto* l = new QVBoxLayout(this);
  auto* steps = new QLabel(tr("1. Photograph the white card or the blank sheet (Capture or Import).  2. Photograph the "
                              "marker sheet (rb-capture markers prints one).  3. Choose each below, Compute, look, "
                              "Store: the Capture view then records the calibration with every photo it takes."));
  steps->setWordWrap(true);
  l->addWidget(steps);
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel(tr("Medium:")));
  medium_ = new QComboBox;
  medium_->setMinimumContentsLength(12);
  connect(medium_, &QComboBox::currentIndexChanged, this, [this] {
    film_->show(file_, detail::chosenMedium(medium_));
  });
  row->addWidget(medium_);
  white_button_ = new QPushButton(tr("Chosen photo is the white / blank sheet"));
  connect(white_button_, &QPushButton::clicked, this, [this] {
    if (auto* it = strip_->currentItem()) setWhite(it->data(Qt::UserRole).toLongLong());
  });
  markers_button_ = new QPushButton(tr("Chosen photo is the marker sheet"));
  connect(markers_button_, &QPushButton::clicked, this, [this] {
    if (auto* it = strip_->currentItem()) setMarkers(it->data(Qt::UserRole).toLongLong());
  });
  compute_button_ = new QPushButton(tr("Compute"));
  connect(compute_button_, &QPushButton::clicked, this, &CalibrateView::compute);
  store_button_ = new QPushButton(tr("Store and use for the next captures"));
  store_button_->setObjectName(QStringLiteral("storeCalibration"));
  connect(store_button_, &QPushButton::clicked, this, [this] { store(); });
  row->addWidget(white_button_);
  row->addWidget(markers_button_);
  row->addWidget(compute_button_);
  row->addWidget(store_button_);
  row->addStretch(1);
  l->addLayout(row);
  auto* chosen = new QHBoxLayout;
  white_label_ = new QLabel;
  markers_label_ = new QLabel;
  chosen->addWidget(white_label_);
  chosen->addWidget(markers_label_);
  l->addLayout(chosen, 0);

  auto* grid = new QGridLayout;
  flat_pane_ = pane(tr("Flat-field map"));
  before_pane_ = pane(tr("Marker sheet as photographed"));
  after_pane_ = pane(tr("Marker sheet calibrated and rectified"));
  grid->addWidget(new QLabel(tr("Flat field (light falloff; brighter = more gain)")), 0, 0);
  grid->addWidget(new QLabel(tr("Before")), 0, 1);
  grid->addWidget(new QLabel(tr("After (flat field, white, rectified)")), 0, 2);
  grid->addWidget(flat_pane_, 1, 0);
  grid->addWidget(before_pane_, 1, 1);
  grid->addWidget(after_pane_, 1, 2);
  grid->setRowStretch(0, 0);
  grid->setRowStretch(1, 1);
  l->addLayout(grid, 1);
  figures_ = new QLabel;
  figures_->setObjectName(QStringLiteral("calibrationFigures"));
  figures_->setWordWrap(true);
  figures_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  l->addWidget(figures_);
  strip_ = new QListWidget;
  strip_->setObjectName(QStringLiteral("calibrateFilmstrip"));
  film_ = new Filmstrip(strip_, &pool_, this);
  l->addWidget(strip_);
  setLibrary(QString());
}

CalibrateView::~CalibrateView() { pool_.waitForDone(); }

void CalibrateView::setLibrary(const QString& file) {
  if (file != file_) {
    white_.reset();
    markers_.reset();
    result_.reset();
  }
  file_ = file;
  if (const QString error = detail::fillMedia(medium_, file); !error.isEmpty()) figures_->setText(error);
  film_->show(file_, detail::chosenMedium(medium_));
  updateControls();
}

bool CalibrateView::selectMedium(const QString& name) { return detail::chooseMedium(medium_, name); }

void CalibrateView::setWhite(std::int64_t id) {
  white_ = id;
  result_.reset();
  updateControls();
}

void CalibrateView::setMarkers(std::int64_t id) {
  markers_ = id;
  result_.reset();
  updateControls();
}

QString CalibrateView::figuresText() const { return figures_->text(); }

void CalibrateView::updateControls() {
  white_label_->setText(white_ ? tr("White / blank sheet: capture %1").arg(*white_) : tr("White / blank sheet: not chosen"));
  markers_label_->setText(markers_ ? tr("Marker sheet: capture %1").arg(*markers_) : tr("Marker sheet: not chosen"));
  compute_button_->setEnabled(!busy_ && (white_ || markers_));
  store_button_->setEnabled(!busy_ && result_ && result_->error.isEmpty());
  white_button_->setEnabled(!file_.isEmpty());
  markers_button_->setEnabled(!file_.isEmpty());
}

void CalibrateView::compute() {
  if (busy_ || file_.isEmpty() || (!white_ && !markers_)) return;
  busy_ = true;
  result_.reset();
  figures_->setText(tr("Computing..."));
  updateControls();
  const std::string file = file_.toStdString();
  const auto w = white_, m = markers_;
  QtConcurrent::run(&pool_, [file, w, m] {
    auto r = std::make_shared<CalibrationPreview>();
    try {
      const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
      capture::CalibrationInputs in;
      in.name = "studio " + capture::nowIso8601();
      if (w) {
        in.white = capture::decodeCapture(lib, *w);
        in.flat = in.white;  // the blank sheet is both the flat field and the white reference
      }
      if (m) in.markers = capture::decodeCapture(lib, *m);
      r->calibration = capture::computeCalibration(in);
      if (!r->calibration.flat_field.empty()) {
        cv::Mat g;
        cv::normalize(r->calibration.flat_field, g, 0, 255, cv::NORM_MINMAX, CV_8U);
        r->flat = toImage(g);
      }
      if (m) {
        r->before = toImage(in.markers);
        r->after = toImage(capture::applyCalibration(in.markers, r->calibration));
      } else if (w) {
        r->before = toImage(in.white);
        capture::ApplyOptions o;
        o.rectify = false;
        r->after = toImage(capture::applyCalibration(in.white, r->calibration, o));
      }
    } catch (const std::exception& e) {
      r->error = q(e.what());
    }
    return r;
  }).then(this, [this](const std::shared_ptr<CalibrationPreview>& r) {
    busy_ = false;
    result_ = r;
    after_ = r->after;
    showIn(flat_pane_, r->flat, tr("No flat field (no blank sheet chosen)"));
    showIn(before_pane_, r->before, tr("Marker sheet as photographed"));
    showIn(after_pane_, r->after, r->error.isEmpty() ? tr("Calibrated") : r->error);
    if (!r->error.isEmpty()) {
      figures_->setText(tr("Not calibrated: %1").arg(r->error));
      figures_->setStyleSheet(QStringLiteral("color: #b00000"));
    } else {
      const db::Calibration& c = r->calibration;
      const QJsonObject p = QJsonDocument::fromJson(QByteArray::fromStdString(c.params_json)).object();
      QString t = tr("White gains R %1, G %2, B %3.").arg(c.white_rgb[0], 0, 'f', 3).arg(c.white_rgb[1], 0, 'f', 3).arg(c.white_rgb[2], 0, 'f', 3);
      if (!c.flat_field.empty()) {
        double lo = 0, hi = 0;
        cv::minMaxLoc(c.flat_field, &lo, &hi);
        t += tr(" Flat field gain %1 .. %2.").arg(lo / 32768.0, 0, 'f', 2).arg(hi / 32768.0, 0, 'f', 2);
      }
      if (c.homography) {
        t += tr(" Rectified sheet %1 x %2 px at %3 px/mm, by %4")
                 .arg(c.rectified_size.width).arg(c.rectified_size.height)
                 .arg(c.px_per_mm.value_or(0), 0, 'f', 1)
                 .arg(p.value(QStringLiteral("rectified_by")).toString());
        if (p.contains(QStringLiteral("markers_found")))
          t += tr(": %1 markers found, reprojection RMS %2 px; the photo shows %3 px/mm.")
                   .arg(p.value(QStringLiteral("markers_found")).toVariant().toList().size())
                   .arg(p.value(QStringLiteral("marker_rms_px")).toDouble(), 0, 'f', 2)
                   .arg(p.value(QStringLiteral("photo_px_per_mm")).toDouble(), 0, 'f', 2);
      }
      figures_->setText(t);
      figures_->setStyleSheet(QString());
    }
    updateControls();
    emit computed(r->error.isEmpty());
  });
}

std::optional<std::int64_t> CalibrateView::store() {
  if (!result_ || !result_->error.isEmpty() || file_.isEmpty()) return std::nullopt;
  try {
    db::Library lib = db::Library::open(file_.toStdString());
    const std::int64_t id = lib.addCalibration(result_->calibration);
    figures_->setText(figuresText() + tr("\nStored as calibration %1: the next captures record it.").arg(id));
    emit calibrationStored(id);
    return id;
  } catch (const std::exception& e) {
    figures_->setText(tr("Not stored: %1").arg(q(e.what())));
    return std::nullopt;
  }
}

}  // namespace realbrush::studio
