#include "media_box.hpp"
#include "realbrush/studio/capture_view.hpp"

#include <algorithm>
#include <chrono>
#include <future>

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPixmap>
#include <QPushButton>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include "realbrush/capture/camera.hpp"
#include "realbrush/capture/import.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/studio/import_view.hpp"

namespace realbrush::studio {

namespace {
QString q(const std::string& s) { return QString::fromStdString(s); }

template <class T>
bool ready(const std::future<T>& f) {
  return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
}

/// What to do about a camera failure, for the user (the capture library's message says what happened).
QString whatToDo(capture::CameraErrorKind k) {
  using K = capture::CameraErrorKind;
  switch (k) {
    case K::Claimed:
      return QObject::tr("Another program holds the camera, usually the desktop's gphoto2 volume monitor: quit it "
                         "(pkill -f gvfs-gphoto2-volume-monitor) or unmount the camera in the file manager, then "
                         "Connect again.");
    case K::Busy: return QObject::tr("The camera is busy (writing the last photo or focusing): wait a moment and try again.");
    case K::Disconnected:
      return QObject::tr("The camera was unplugged or the transfer broke off; that photo was not stored. Check the "
                         "cable and that the camera is on, then Detect and Connect again.");
    case K::NotFound: return QObject::tr("Detect lists the cameras and webcams that are connected now.");
    case K::NotSupported: return QObject::tr("This device cannot do that; the other controls still work.");
    case K::Timeout: return QObject::tr("Try again; if it keeps timing out, reconnect the camera.");
    default: return QString();
  }
}

QImage toImage(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) return {};
  return QImage(bgr.data, bgr.cols, bgr.rows, static_cast<qsizetype>(bgr.step), QImage::Format_BGR888).copy();
}

const char* kFakeEntry = "fake-folder";
const char* kDiskEntry = "disk-folder";
}  // namespace

CaptureView::CaptureView(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("captureView"));
  pool_.setMaxThreadCount(1);
  poll_timer_ = new QTimer(this);
  poll_timer_->setInterval(10);
  connect(poll_timer_, &QTimer::timeout, this, &CaptureView::poll);

  auto* l = new QVBoxLayout(this);
  auto* row = new QHBoxLayout;
  camera_combo_ = new QComboBox;
  camera_combo_->setObjectName(QStringLiteral("cameraCombo"));
  camera_combo_->setMinimumContentsLength(28);
  camera_combo_->addItem(tr("Fake camera (replays a folder of photos)..."), QString::fromLatin1(kFakeEntry));
  camera_combo_->addItem(tr("Camera folder (libgphoto2 Directory Browse)..."), QString::fromLatin1(kDiskEntry));
  detect_button_ = new QPushButton(tr("Detect"));
  detect_button_->setToolTip(tr("Find cameras (libgphoto2, USB) and webcams (V4L2)"));
  connect(detect_button_, &QPushButton::clicked, this, &CaptureView::detect);
  connect_button_ = new QPushButton(tr("Connect"));
  connect_button_->setObjectName(QStringLiteral("connectCamera"));
  connect(connect_button_, &QPushButton::clicked, this, [this] {
    if (connected_) disconnectCamera();
    else connectChosen();
  });
  row->addWidget(new QLabel(tr("Camera:")));
  row->addWidget(camera_combo_, 1);
  row->addWidget(detect_button_);
  row->addWidget(connect_button_);
  row->addSpacing(16);
  row->addWidget(new QLabel(tr("Into medium:")));
  medium_ = new QComboBox;
  medium_->setMinimumContentsLength(12);
  connect(medium_, &QComboBox::currentIndexChanged, this, [this] { film_->show(file_, medium()); });
  row->addWidget(medium_);
  l->addLayout(row);

  auto* body = new QHBoxLayout;
  auto* left = new QVBoxLayout;
  live_label_ = new QLabel(tr("No camera connected."));
  live_label_->setObjectName(QStringLiteral("liveView"));
  live_label_->setAlignment(Qt::AlignCenter);
  live_label_->setMinimumSize(480, 320);
  live_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Ignored);
  live_label_->setStyleSheet(QStringLiteral("background: #303034; color: #dddddd"));
  left->addWidget(live_label_, 1);
  auto* lrow = new QHBoxLayout;
  live_box_ = new QCheckBox(tr("Live view"));
  connect(live_box_, &QCheckBox::toggled, this, &CaptureView::setLiveView);
  live_info_ = new QLabel;
  lrow->addWidget(live_box_);
  lrow->addWidget(live_info_, 1);
  left->addLayout(lrow);
  body->addLayout(left, 3);

  auto* right = new QVBoxLayout;
  auto* shoot = new QGroupBox(tr("Capture"));
  auto* sl = new QVBoxLayout(shoot);
  capture_button_ = new QPushButton(tr("Capture"));
  capture_button_->setObjectName(QStringLiteral("captureButton"));
  capture_button_->setToolTip(tr("Take one photo and store it, with the camera's settings (Space)"));
  capture_button_->setShortcut(QKeySequence(Qt::Key_Space));
  connect(capture_button_, &QPushButton::clicked, this, &CaptureView::captureOne);
  sl->addWidget(capture_button_);
  auto* srow = new QHBoxLayout;
  series_count_ = new QSpinBox;
  series_count_->setRange(2, 10000);
  series_count_->setValue(5);
  series_count_->setSuffix(tr(" photos"));
  series_interval_ = new QDoubleSpinBox;
  series_interval_->setRange(0.0, 3600.0);
  series_interval_->setValue(2.0);
  series_interval_->setSuffix(tr(" s apart"));
  srow->addWidget(series_count_);
  srow->addWidget(series_interval_);
  sl->addLayout(srow);
  series_button_ = new QPushButton(tr("Start series"));
  connect(series_button_, &QPushButton::clicked, this, [this] {
    if (seriesRunning()) stopSeries();
    else startSeries(series_count_->value(), series_interval_->value());
  });
  sl->addWidget(series_button_);
  calibration_label_ = new QLabel(tr("No calibration: photos are stored as taken (Calibrate makes one)."));
  calibration_label_->setWordWrap(true);
  sl->addWidget(calibration_label_);
  right->addWidget(shoot);

  props_group_ = new QGroupBox(tr("Camera properties"));
  props_form_ = new QFormLayout(props_group_);
  right->addWidget(props_group_);

  auto* card = new QGroupBox(tr("Photos on the camera"));
  auto* cl = new QVBoxLayout(card);
  card_list_ = new QListWidget;
  card_list_->setObjectName(QStringLiteral("cardList"));
  card_list_->setMaximumHeight(120);
  auto* crow = new QHBoxLayout;
  list_button_ = new QPushButton(tr("List"));
  connect(list_button_, &QPushButton::clicked, this, &CaptureView::listCard);
  download_button_ = new QPushButton(tr("Download all"));
  connect(download_button_, &QPushButton::clicked, this, &CaptureView::downloadAll);
  crow->addWidget(list_button_);
  crow->addWidget(download_button_);
  cl->addWidget(card_list_);
  cl->addLayout(crow);
  right->addWidget(card);

  message_ = new QLabel;
  message_->setObjectName(QStringLiteral("cameraMessage"));
  message_->setWordWrap(true);
  message_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  message_->setMinimumHeight(5 * message_->fontMetrics().lineSpacing());
  message_->setAlignment(Qt::AlignLeft | Qt::AlignTop);
  right->addWidget(message_, 1);
  auto* rw = new QWidget;
  rw->setLayout(right);
  rw->setMaximumWidth(380);
  body->addWidget(rw, 1);
  l->addLayout(body, 1);

  strip_ = new QListWidget;
  strip_->setObjectName(QStringLiteral("captureFilmstrip"));
  film_ = new Filmstrip(strip_, &pool_, this);
  l->addWidget(strip_);

  setLibrary(QString());
}

CaptureView::~CaptureView() {
  live_ = false;
  series_left_ = 0;
  camera_.reset();  // closes the device on its worker and joins it
  pool_.waitForDone();
}

void CaptureView::setLibrary(const QString& file) {
  file_ = file;
  if (const QString error = detail::fillMedia(medium_, file); !error.isEmpty()) say(error, true);
  film_->show(file_, medium());
  connect_button_->setText(connected_ ? tr("Disconnect") : tr("Connect"));
  const bool can_store = connected_ && medium();
  capture_button_->setEnabled(can_store);
  series_button_->setEnabled(can_store);
  download_button_->setEnabled(can_store && !card_.empty());
  list_button_->setEnabled(connected_);
  live_box_->setEnabled(connected_);
}

bool CaptureView::selectMedium(const QString& name) { return detail::chooseMedium(medium_, name); }

std::optional<std::int64_t> CaptureView::medium() const {
  return detail::chosenMedium(medium_);
}

QString CaptureView::messageText() const { return message_->text(); }
bool CaptureView::thumbnailsLoading() const { return film_->loading(); }

void CaptureView::setCalibration(std::optional<std::int64_t> id) {
  calibration_ = id;
  calibration_label_->setText(id ? tr("Each photo is stored with calibration %1 (the original bytes unchanged).").arg(*id)
                                 : tr("No calibration: photos are stored as taken (Calibrate makes one)."));
}
int CaptureView::cardFiles() const { return static_cast<int>(card_.size()); }

void CaptureView::say(const QString& text, bool error) {
  message_->setText(text);
  message_->setStyleSheet(error ? QStringLiteral("color: #b00000") : QString());
  if (error) emit cameraFailed(text);
}

void CaptureView::failed(const std::exception& e, const QString& doing) {
  ++failures_;
  QString text = tr("%1: %2").arg(doing, q(e.what()));
  if (const auto* ce = dynamic_cast<const capture::CameraError*>(&e)) {
    const QString hint = whatToDo(ce->kind());
    if (!hint.isEmpty()) text += QStringLiteral("\n") + hint;
    if (ce->kind() == capture::CameraErrorKind::Disconnected) {
      // The device is gone: drop it, so the next try starts from Detect/Connect.
      say(text, true);
      disconnectCamera();
      message_->setText(text);
      return;
    }
  }
  say(text, true);
}

void CaptureView::whenDone(Job j) {
  jobs_.push_back(std::move(j));
  if (!poll_timer_->isActive()) poll_timer_->start();
}

void CaptureView::poll() {
  // Each job checks its own future without waiting; finished ones go.
  for (std::size_t n = jobs_.size(); n > 0; --n) {
    Job j = std::move(jobs_.front());
    jobs_.pop_front();
    if (!j()) jobs_.push_back(std::move(j));
  }
  if (jobs_.empty()) poll_timer_->stop();
}

void CaptureView::connectChosen() {
  const QString kind = camera_combo_->currentData().toString();
  if (kind == QLatin1String(kFakeEntry) || kind == QLatin1String(kDiskEntry)) {
    const QString d = QFileDialog::getExistingDirectory(this, kind == QLatin1String(kFakeEntry)
                                                                  ? tr("Folder of photos the fake camera replays")
                                                                  : tr("Folder the Directory Browse camera shows"));
    if (d.isEmpty()) return;
    connectSpec(kind == QLatin1String(kFakeEntry) ? QStringLiteral("fake:") + d : QStringLiteral("Directory Browse@disk:") + d);
  } else {
    connectSpec(kind);
  }
}

void CaptureView::connectSpec(const QString& spec) {
  std::unique_ptr<capture::CameraDevice> d;
  try {
    d = capture::makeCameraFromSpec(spec.toStdString());
  } catch (const std::exception& e) {
    failed(e, tr("Connect %1").arg(spec));
    return;
  }
  connectDevice(std::move(d));
}

void CaptureView::connectDevice(std::unique_ptr<capture::CameraDevice> device) {
  disconnectCamera();
  camera_ = std::make_unique<capture::Camera>(std::move(device));
  const QString name = q(camera_->info().model);
  say(tr("Connecting %1...").arg(name));
  auto f = std::make_shared<std::future<void>>(camera_->open());
  capture::Camera* cam = camera_.get();
  whenDone([this, f, cam, name] {
    if (!ready(*f)) return false;
    if (cam != camera_.get()) return true;  // replaced meanwhile
    try {
      f->get();
    } catch (const std::exception& e) {
      camera_.reset();
      failed(e, tr("Connect %1").arg(name));
      return true;
    }
    onConnected();
    return true;
  });
}

void CaptureView::onConnected() {
  connected_ = true;
  const capture::CameraInfo info = camera_->info();
  say(tr("Connected: %1 (%2, %3).").arg(q(info.model), q(info.backend), q(info.port)));
  live_label_->setText(tr("Connected. Live view shows what the camera sees."));
  setLibrary(file_);
  emit connectedChanged(true);
  showProperties();
}

void CaptureView::disconnectCamera() {
  const bool was = connected_;
  live_ = false;
  {
    const QSignalBlocker b(live_box_);
    live_box_->setChecked(false);
  }
  series_left_ = 0;
  frame_pending_ = false;
  connected_ = false;
  card_.clear();
  card_list_->clear();
  // The camera's destructor finishes its queue (a frame being read) and closes the device:
  // on a worker, so the GUI does not wait for it. Pending jobs see another camera and end.
  if (camera_) {
    std::shared_ptr<capture::Camera> old(std::move(camera_));
    (void)QtConcurrent::run(&pool_, [old]() mutable { old.reset(); });
  }
  while (props_form_->rowCount() > 0) props_form_->removeRow(0);
  series_button_->setText(tr("Start series"));
  live_label_->setText(tr("No camera connected."));
  setLibrary(file_);
  if (was) emit connectedChanged(false);
}

void CaptureView::setLiveView(bool on) {
  if (on && !connected_) on = false;
  live_ = on;
  {
    const QSignalBlocker b(live_box_);
    live_box_->setChecked(on);
  }
  if (on) {
    fps_clock_.start();
    fps_count_ = 0;
    requestFrame();
  } else {
    live_info_->setText(live_frames_ ? tr("%1 frames").arg(live_frames_) : QString());
  }
}

void CaptureView::requestFrame() {
  if (!live_ || !camera_ || frame_pending_) return;
  frame_pending_ = true;
  auto f = std::make_shared<std::future<cv::Mat>>(camera_->liveViewFrame());
  capture::Camera* cam = camera_.get();
  whenDone([this, f, cam] {
    if (!ready(*f)) return false;
    if (cam != camera_.get()) return true;
    frame_pending_ = false;
    try {
      const cv::Mat m = f->get();
      frame_ = toImage(m);
      ++live_frames_;
      ++fps_count_;
      if (fps_clock_.elapsed() >= 1000) {
        live_fps_ = fps_count_ * 1000.0 / fps_clock_.elapsed();
        fps_clock_.restart();
        fps_count_ = 0;
      }
      if (!frame_.isNull())
        live_label_->setPixmap(QPixmap::fromImage(frame_).scaled(live_label_->size(), Qt::KeepAspectRatio, Qt::SmoothTransformation));
      live_info_->setText(live_fps_ > 0 ? tr("%1 x %2, %3 frames/s").arg(m.cols).arg(m.rows).arg(live_fps_, 0, 'f', 1)
                                        : tr("%1 x %2, %3 frames").arg(m.cols).arg(m.rows).arg(live_frames_));
    } catch (const std::exception& e) {
      setLiveView(false);
      failed(e, tr("Live view"));
      return true;
    }
    requestFrame();  // at the device's own rate: the next as soon as this one is in
    return true;
  });
}

void CaptureView::captureOne() {
  if (!camera_ || !connected_) {
    say(tr("Connect a camera first."), true);
    return;
  }
  if (!medium()) {
    say(tr("Choose the medium the photos are of (or create one in the Library view)."), true);
    return;
  }
  auto f = std::make_shared<std::future<capture::Photo>>(camera_->captureOne());
  capture::Camera* cam = camera_.get();
  say(tr("Capturing..."));
  whenDone([this, f, cam] {
    if (!ready(*f)) return false;
    if (cam != camera_.get()) return true;
    try {
      store(f->get());
    } catch (const std::exception& e) {
      failed(e, tr("Capture"));
      shotDone();
    }
    return true;
  });
}

void CaptureView::store(const capture::Photo& p) {
  ++storing_;
  const std::string file = file_.toStdString();
  const std::int64_t m = *medium();
  const std::optional<std::int64_t> cal = calibration_;
  // storePhoto decodes and hashes the photo and writes the library: off the GUI thread.
  QtConcurrent::run(&pool_, [file, m, p, cal] {
    capture::ImportOutcome o;
    try {
      db::Library lib = db::Library::open(file);
      capture::ImportOptions opts;
      // In the photo's own transaction: it is stored with its calibration or not at all.
      if (cal) opts.with_capture = [&lib, cal](std::int64_t id) { lib.setCaptureCalibration(id, cal); };
      o = capture::storePhoto(lib, m, p, opts);
    } catch (const std::exception& e) {
      o.status = capture::ImportOutcome::Status::Failed;
      o.message = p.original_name + ": " + e.what();
    }
    return o;
  }).then(this, [this](const capture::ImportOutcome& o) {
    --storing_;
    using S = capture::ImportOutcome::Status;
    if (o.status == S::Failed) {
      ++failures_;
      say(tr("Not stored: %1").arg(q(o.message)), true);
    } else {
      if (o.capture_id) stored_.push_back(*o.capture_id);
      say(o.status == S::Imported ? tr("Stored %1").arg(q(o.message)) : tr("Already in the medium: %1").arg(q(o.message)));
      film_->show(file_, medium());
      if (o.capture_id && o.status == S::Imported) emit photoStored(*o.capture_id);
    }
    shotDone();
  });
}

void CaptureView::shotDone() {
  if (series_left_ <= 0) return;
  if (--series_left_ == 0) {
    series_button_->setText(tr("Start series"));
    say(message_->text() + tr("\nSeries done."));
    return;
  }
  QTimer::singleShot(series_interval_ms_, this, [this] {
    if (series_left_ > 0 && connected_) captureOne();
    else if (series_left_ > 0) stopSeries();
  });
}

void CaptureView::startSeries(int count, double interval_s) {
  if (!connected_ || count < 1) return;
  series_left_ = count;
  series_interval_ms_ = static_cast<int>(interval_s * 1000);
  series_button_->setText(tr("Stop series"));
  captureOne();
}

void CaptureView::stopSeries() {
  series_left_ = 0;
  series_button_->setText(tr("Start series"));
}

void CaptureView::showProperties() {
  if (!camera_) return;
  auto f = std::make_shared<std::future<std::vector<capture::Property>>>(camera_->properties());
  capture::Camera* cam = camera_.get();
  whenDone([this, f, cam] {
    if (!ready(*f)) return false;
    if (cam != camera_.get()) return true;
    std::vector<capture::Property> props;
    try {
      props = f->get();
    } catch (const std::exception& e) {
      auto* l = new QLabel(q(e.what()));
      l->setWordWrap(true);
      props_form_->addRow(l);
      return true;
    }
    for (const auto& p : props) {
      const QString name = q(p.name);
      if (!p.choices.empty() && !p.read_only) {
        auto* c = new QComboBox;
        c->setObjectName(QStringLiteral("prop-") + name);
        for (const auto& v : p.choices) c->addItem(q(v));
        c->setCurrentText(q(p.value));
        connect(c, &QComboBox::textActivated, this, [this, name](const QString& v) {
          if (!camera_) return;
          auto sf = std::make_shared<std::future<void>>(camera_->setProperty(name.toStdString(), v.toStdString()));
          capture::Camera* cam2 = camera_.get();
          whenDone([this, sf, cam2, name, v] {
            if (!ready(*sf)) return false;
            if (cam2 != camera_.get()) return true;
            try {
              sf->get();
              say(tr("%1 set to %2.").arg(name, v));
            } catch (const std::exception& e) {
              failed(e, tr("Set %1").arg(name));
            }
            return true;
          });
        });
        props_form_->addRow(q(p.label), c);
      } else {
        auto* l = new QLabel(q(p.value));
        l->setObjectName(QStringLiteral("prop-") + name);
        props_form_->addRow(q(p.label), l);
      }
    }
    return true;
  });
}

void CaptureView::listCard() {
  if (!camera_) return;
  auto f = std::make_shared<std::future<std::vector<std::string>>>(camera_->listFiles());
  capture::Camera* cam = camera_.get();
  whenDone([this, f, cam] {
    if (!ready(*f)) return false;
    if (cam != camera_.get()) return true;
    try {
      card_ = f->get();
      card_list_->clear();
      for (const auto& n : card_) card_list_->addItem(q(n));
      say(tr("%1 photos on the camera.").arg(card_.size()));
    } catch (const std::exception& e) {
      failed(e, tr("List the camera's photos"));
    }
    setLibrary(file_);
    return true;
  });
}

void CaptureView::downloadAll() {
  if (!camera_ || !medium()) return;
  for (const auto& name : card_) {
    auto f = std::make_shared<std::future<capture::Photo>>(camera_->downloadFile(name));
    capture::Camera* cam = camera_.get();
    whenDone([this, f, cam, name] {
      if (!ready(*f)) return false;
      if (cam != camera_.get()) return true;
      try {
        store(f->get());
      } catch (const std::exception& e) {
        failed(e, tr("Download %1").arg(q(name)));
      }
      return true;
    });
  }
}

void CaptureView::detect() {
  if (detecting_) return;
  detecting_ = true;
  detect_button_->setEnabled(false);
  say(tr("Detecting cameras and webcams..."));
  QtConcurrent::run(&pool_, [] {
    std::vector<capture::CameraInfo> found;
    std::string error;
    try {
      found = capture::detectCameras();
    } catch (const std::exception& e) {
      error = e.what();
    }
    return std::make_pair(found, error);
  }).then(this, [this](const std::pair<std::vector<capture::CameraInfo>, std::string>& r) {
    detecting_ = false;
    detect_button_->setEnabled(true);
    while (camera_combo_->count() > 2) camera_combo_->removeItem(2);
    detected_.clear();
    for (const auto& c : r.first) {
      camera_combo_->addItem(tr("%1 (%2, %3)").arg(q(c.model), q(c.backend), q(c.port)), q(c.spec()));
      detected_ << q(c.spec());
    }
    if (!r.second.empty()) say(tr("Detect: %1").arg(q(r.second)), true);
    else if (r.first.empty())
      say(tr("No camera or webcam found. Is it connected, switched on and in PC/PTP mode? (On a desktop the gvfs "
             "volume monitor may hold it.) The fake camera and a camera folder work without one."));
    else {
      camera_combo_->setCurrentIndex(2);
      say(tr("Found %1.").arg(detected_.join(QStringLiteral(", "))));
    }
  });
}


}  // namespace realbrush::studio
