#include "media_box.hpp"
#include "realbrush/studio/import_view.hpp"

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <mutex>
#include <unordered_map>

#include <QComboBox>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QIcon>
#include <QImage>
#include <QJsonDocument>
#include <QLabel>
#include <QListWidget>
#include <QMimeData>
#include <QPixmap>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSplitter>
#include <QTreeWidget>
#include <QUrl>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include <opencv2/imgproc.hpp>

#include "realbrush/capture/import.hpp"
#include "realbrush/db/library.hpp"

namespace fs = std::filesystem;

namespace realbrush::studio {

namespace {
QString q(const std::string& s) { return QString::fromStdString(s); }
constexpr int kStripThumb = 96;

QImage thumbOf(const cv::Mat& photo) {
  cv::Mat c = photo;
  if (c.depth() == CV_16U) c.convertTo(c, CV_8U, 1.0 / 257.0);
  if (c.channels() == 1) cv::cvtColor(c, c, cv::COLOR_GRAY2BGR);
  if (c.channels() == 4) cv::cvtColor(c, c, cv::COLOR_BGRA2BGR);
  const double f = std::min(double(kStripThumb) / c.cols, double(kStripThumb) / c.rows);
  cv::Mat small;
  cv::resize(c, small, cv::Size(std::max(1, int(c.cols * f)), std::max(1, int(c.rows * f))), 0, 0, cv::INTER_AREA);
  return QImage(small.data, small.cols, small.rows, static_cast<qsizetype>(small.step), QImage::Format_BGR888).copy();
}

/// Thumbnails by the photo's SHA-256, shared by every filmstrip (and thread).
struct ThumbCache {
  std::mutex mutex;
  std::unordered_map<std::string, QImage> images;
  std::atomic<int> decoded{0};
  std::optional<QImage> find(const std::string& sha) {
    if (sha.empty()) return std::nullopt;
    std::lock_guard lock(mutex);
    const auto it = images.find(sha);
    if (it == images.end()) return std::nullopt;
    return it->second;
  }
  void put(const std::string& sha, const QImage& img) {
    if (sha.empty()) return;
    std::lock_guard lock(mutex);
    if (images.size() >= 2000) images.clear();  // ~27 KB each: a bound, not a policy
    images[sha] = img;
  }
};
ThumbCache& thumbCache() {
  // Never destroyed: its QImages must not be freed after QGuiApplication is gone (a QImage
  // made into a QPixmap runs Qt's pixmap cleanup hooks when freed) at static destruction.
  static ThumbCache* c = new ThumbCache;
  return *c;
}
}  // namespace

int Filmstrip::thumbnailsDecoded() { return thumbCache().decoded.load(); }

struct FilmstripThumbs {
  std::uint64_t generation = 0;
  std::vector<std::pair<std::int64_t, QImage>> images;
};

Filmstrip::Filmstrip(QListWidget* list, QThreadPool* pool, QObject* parent) : QObject(parent), list_(list), pool_(pool) {
  list_->setViewMode(QListView::IconMode);
  list_->setFlow(QListView::LeftToRight);
  list_->setWrapping(false);
  list_->setIconSize(QSize(kStripThumb, kStripThumb));
  list_->setMovement(QListView::Static);
  // A fixed grid: the items come before their thumbnails (uniform sizes would keep the
  // text-only size of the first).
  list_->setGridSize(QSize(kStripThumb + 24, kStripThumb + 24));
  list_->setTextElideMode(Qt::ElideMiddle);
  list_->setFixedHeight(kStripThumb + 44);
  list_->setHorizontalScrollBarPolicy(Qt::ScrollBarAsNeeded);
}

bool Filmstrip::loading() const { return watch_ && watch_->isRunning(); }

bool Filmstrip::eventFilter(QObject* watched, QEvent* e) {
  if (watched == list_ && e->type() == QEvent::Show && pending_) fill();
  return QObject::eventFilter(watched, e);
}

void Filmstrip::show(const QString& library, std::optional<std::int64_t> medium) {
  ++generation_;
  library_ = library;
  medium_ = medium;
  // In a window on screen, a view behind another tab waits until it is shown.
  if (list_->window()->isVisible() && !list_->isVisible()) {
    if (!pending_) list_->installEventFilter(this);
    pending_ = true;
    return;
  }
  fill();
}

void Filmstrip::fill() {
  if (pending_) list_->removeEventFilter(this);
  pending_ = false;
  ++generation_;
  list_->clear();
  if (library_.isEmpty() || !medium_) return;
  const QString library = library_;
  std::vector<std::pair<std::int64_t, std::string>> ids;
  try {
    const db::Library lib = db::Library::open(library.toStdString(), db::OpenMode::ReadOnly);
    for (const auto& c : lib.captures(*medium_)) {
      auto* it = new QListWidgetItem(q(c.original_name.empty() ? "#" + std::to_string(c.id) : c.original_name));
      it->setData(Qt::UserRole, QVariant::fromValue<qlonglong>(c.id));
      it->setToolTip(tr("%1\n%2x%3 %4, %5").arg(q(c.original_name)).arg(c.width).arg(c.height).arg(q(c.format), q(c.source)));
      if (const auto img = thumbCache().find(c.sha256)) it->setIcon(QIcon(QPixmap::fromImage(*img)));
      else ids.emplace_back(c.id, c.sha256);
      list_->addItem(it);
    }
  } catch (const std::exception&) {
    return;
  }
  if (ids.empty()) return;  // every thumbnail known already
  if (!watch_) {
    watch_ = new QFutureWatcher<std::shared_ptr<FilmstripThumbs>>(this);
    connect(watch_, &QFutureWatcherBase::finished, this, &Filmstrip::onThumbs);
  }
  const std::uint64_t gen = generation_;
  const std::string file = library.toStdString();
  watch_->setFuture(QtConcurrent::run(pool_, [gen, file, ids] {
    auto r = std::make_shared<FilmstripThumbs>();
    r->generation = gen;
    try {
      const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
      for (const auto& [id, sha] : ids) {
        try {
          r->images.emplace_back(id, thumbOf(capture::decodeCapture(lib, id)));
          ++thumbCache().decoded;
          thumbCache().put(sha, r->images.back().second);
        } catch (const std::exception&) {
          // undecodable: the item keeps its name without a picture
        }
      }
    } catch (const std::exception&) {
    }
    return r;
  }));
}

void Filmstrip::onThumbs() {
  const auto r = watch_->result();
  if (!r || r->generation != generation_) return;
  for (const auto& [id, img] : r->images)
    for (int i = 0; i < list_->count(); ++i)
      if (list_->item(i)->data(Qt::UserRole).toLongLong() == id) list_->item(i)->setIcon(QIcon(QPixmap::fromImage(img)));
}

// --- ImportView ------------------------------------------------------------------------------

ImportView::ImportView(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("importView"));
  setAcceptDrops(true);
  pool_.setMaxThreadCount(1);
  auto* l = new QVBoxLayout(this);
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel(tr("Into medium:")));
  medium_ = new QComboBox;
  medium_->setObjectName(QStringLiteral("importMedium"));
  medium_->setMinimumContentsLength(16);
  connect(medium_, &QComboBox::currentIndexChanged, this, [this] { film_->show(file_, medium()); });
  row->addWidget(medium_);
  files_button_ = new QPushButton(tr("Add files..."));
  connect(files_button_, &QPushButton::clicked, this, [this] {
    const QStringList f = QFileDialog::getOpenFileNames(
        this, tr("Import photos"), QString(),
        tr("Photos (*.jpg *.jpeg *.png *.tif *.tiff *.cr2 *.cr3 *.nef *.arw *.dng *.orf *.rw2 *.raf);;All files (*)"));
    if (!f.isEmpty()) importPaths(f);
  });
  folder_button_ = new QPushButton(tr("Add folder..."));
  connect(folder_button_, &QPushButton::clicked, this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, tr("Import a folder of photos"));
    if (!d.isEmpty()) importPaths({d});
  });
  row->addWidget(files_button_);
  row->addWidget(folder_button_);
  row->addStretch(1);
  l->addLayout(row);

  auto* drop = new QLabel(tr("Drop photo files or folders here. JPEG, PNG, TIFF (8/16 bit) and camera RAW; each photo "
                             "is stored whole as taken, with its EXIF; the same bytes twice are a duplicate. "
                             "(rb-capture import does the same.)"));
  drop->setWordWrap(true);
  drop->setFrameShape(QFrame::StyledPanel);
  drop->setMinimumHeight(48);
  drop->setAlignment(Qt::AlignCenter);
  l->addWidget(drop);
  progress_ = new QProgressBar;
  progress_->setObjectName(QStringLiteral("importProgress"));
  progress_->setRange(0, 1);
  progress_->setValue(0);
  progress_->setFormat(tr("%v / %m"));
  l->addWidget(progress_);
  status_ = new QLabel;
  status_->setWordWrap(true);
  l->addWidget(status_);

  auto* split = new QSplitter(Qt::Horizontal);
  results_ = new QTreeWidget;
  results_->setObjectName(QStringLiteral("importResults"));
  results_->setRootIsDecorated(false);
  results_->setColumnCount(3);
  results_->setHeaderLabels({tr("File"), tr("Result"), tr("Message")});
  results_->header()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  results_->header()->setSectionResizeMode(1, QHeaderView::ResizeToContents);
  split->addWidget(results_);
  exif_ = new QPlainTextEdit;
  exif_->setObjectName(QStringLiteral("exifText"));
  exif_->setReadOnly(true);
  exif_->setPlaceholderText(tr("Choose a photo in the filmstrip: its EXIF and how it was taken"));
  split->addWidget(exif_);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  l->addWidget(split, 1);

  strip_ = new QListWidget;
  strip_->setObjectName(QStringLiteral("importFilmstrip"));
  film_ = new Filmstrip(strip_, &pool_, this);
  connect(strip_, &QListWidget::currentItemChanged, this, &ImportView::showCapture);
  l->addWidget(strip_);
  setLibrary(QString());
}

ImportView::~ImportView() { pool_.waitForDone(); }

void ImportView::setLibrary(const QString& file) {
  file_ = file;
  if (const QString error = detail::fillMedia(medium_, file); !error.isEmpty()) status_->setText(error);
  const bool ok = !file.isEmpty() && medium_->count() > 0;
  files_button_->setEnabled(ok && !busy_);
  folder_button_->setEnabled(ok && !busy_);
  if (file.isEmpty()) status_->setText(tr("Open or create a library first (Library view)."));
  else if (medium_->count() == 0) status_->setText(tr("The library has no medium yet: Library > New medium."));
  else if (!busy_) status_->clear();
  film_->show(file_, medium());
}

std::optional<std::int64_t> ImportView::medium() const {
  return detail::chosenMedium(medium_);
}

bool ImportView::selectMedium(const QString& name) { return detail::chooseMedium(medium_, name); }

bool ImportView::thumbnailsLoading() const { return film_->loading(); }
QString ImportView::exifText() const { return exif_->toPlainText(); }
QString ImportView::statusText() const { return status_->text(); }

void ImportView::dragEnterEvent(QDragEnterEvent* e) {
  if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void ImportView::dropEvent(QDropEvent* e) {
  QStringList paths;
  for (const QUrl& u : e->mimeData()->urls())
    if (u.isLocalFile()) paths << u.toLocalFile();
  if (paths.isEmpty()) return;
  e->acceptProposedAction();
  importPaths(paths);
}

void ImportView::importPaths(const QStringList& paths) {
  const auto m = medium();
  if (busy_ || file_.isEmpty() || !m) {
    status_->setText(busy_ ? tr("An import is running: wait for it to finish.")
                           : tr("Choose a library and a medium before importing."));
    return;
  }
  std::vector<fs::path> in;
  for (const QString& p : paths) in.emplace_back(p.toStdString());
  std::vector<fs::path> files;
  try {
    files = capture::expandImportPaths(in);
  } catch (const std::exception& e) {
    status_->setText(tr("Not imported: %1").arg(q(e.what())));
    return;
  }
  if (files.empty()) {
    status_->setText(tr("No photos there (JPEG, PNG, TIFF or RAW files)."));
    return;
  }
  busy_ = true;
  imported_ = duplicates_ = failed_ = 0;
  results_->clear();
  progress_->setRange(0, static_cast<int>(files.size()));
  progress_->setValue(0);
  files_button_->setEnabled(false);
  folder_button_->setEnabled(false);
  medium_->setEnabled(false);
  status_->setText(tr("Importing %1 photos...").arg(files.size()));
  if (!watch_) {
    watch_ = new QFutureWatcher<void>(this);
    connect(watch_, &QFutureWatcherBase::finished, this, &ImportView::onImported);
  }
  const std::string lib_file = file_.toStdString();
  const std::int64_t medium_id = *m;
  watch_->setFuture(QtConcurrent::run(&pool_, [this, lib_file, medium_id, files] {
    std::optional<db::Library> lib;
    try {
      lib.emplace(db::Library::open(lib_file));
    } catch (const std::exception& e) {
      const QString msg = q(e.what());
      QMetaObject::invokeMethod(this, [this, msg] { status_->setText(tr("Cannot open the library: %1").arg(msg)); },
                                Qt::QueuedConnection);
      return;
    }
    for (std::size_t i = 0; i < files.size(); ++i) {
      // One transaction per photo; a bad file fails alone and leaves the library as it was.
      const capture::ImportOutcome o = capture::importFile(*lib, medium_id, files[i]);
      const int done = static_cast<int>(i + 1);
      QMetaObject::invokeMethod(this, [this, o, done] {
        using S = capture::ImportOutcome::Status;
        const QString status = o.status == S::Imported ? tr("imported") : o.status == S::Duplicate ? tr("duplicate") : tr("failed");
        (o.status == S::Imported ? imported_ : o.status == S::Duplicate ? duplicates_ : failed_)++;
        auto* it = new QTreeWidgetItem(results_, {QFileInfo(q(o.file.string())).fileName(), status, q(o.message)});
        it->setToolTip(0, q(o.file.string()));
        it->setToolTip(2, q(o.message));
        if (o.capture_id) it->setData(0, Qt::UserRole, QVariant::fromValue<qlonglong>(*o.capture_id));
        if (o.status == S::Failed)
          for (int c = 0; c < 3; ++c) it->setForeground(c, QBrush(QColor(180, 0, 0)));
        results_->scrollToItem(it);
        progress_->setValue(done);
      }, Qt::QueuedConnection);
    }
  }));
}

void ImportView::onImported() {
  busy_ = false;
  medium_->setEnabled(true);
  status_->setText(tr("%1 imported, %2 duplicates (already in the medium), %3 failed.").arg(imported_).arg(duplicates_).arg(failed_));
  setLibrary(file_);
  emit importFinished(imported_, duplicates_, failed_);
}

void ImportView::showCapture() {
  QListWidgetItem* it = strip_->currentItem();
  if (!it || file_.isEmpty()) {
    exif_->clear();
    return;
  }
  try {
    const db::Library lib = db::Library::open(file_.toStdString(), db::OpenMode::ReadOnly);
    const db::Capture c = lib.capture(it->data(Qt::UserRole).toLongLong(), false);
    QString t = tr("%1\n%2 x %3 %4, source %5").arg(q(c.original_name)).arg(c.width).arg(c.height).arg(q(c.format), q(c.source));
    if (!c.camera_model.empty()) t += tr("\ncamera %1 %2 %3").arg(q(c.camera_model), q(c.camera_serial), q(c.port));
    if (!c.taken_at.empty()) t += tr("\ntaken %1").arg(q(c.taken_at));
    if (c.calibration_id) t += tr("\ncalibration %1").arg(*c.calibration_id);
    const QJsonDocument j = QJsonDocument::fromJson(QByteArray::fromStdString(c.metadata_json));
    t += QStringLiteral("\n\n") + (j.isNull() ? q(c.metadata_json) : QString::fromUtf8(j.toJson(QJsonDocument::Indented)));
    exif_->setPlainText(t);
  } catch (const std::exception& e) {
    exif_->setPlainText(q(e.what()));
  }
}

}  // namespace realbrush::studio
