#include "realbrush/studio/studio_window.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QButtonGroup>
#include <QCheckBox>
#include <QCloseEvent>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QFileInfo>
#include <QGroupBox>
#include <QHeaderView>
#include <QKeySequence>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QPainter>
#include <QProgressBar>
#include <QPushButton>
#include <QRadioButton>
#include <QSlider>
#include <QSplitter>
#include <QStatusBar>
#include <QToolBar>
#include <QTreeWidget>
#include <QUndoCommand>
#include <QUndoStack>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/annotate/overlay.hpp"
#include "realbrush/runtime/exemplar_data.hpp"

namespace fs = std::filesystem;

namespace realbrush::studio {

namespace {

QString q(const std::string& s) { return QString::fromStdString(s); }

QImage toImage(const cv::Mat& bgr) {
  return QImage(bgr.data, bgr.cols, bgr.rows, static_cast<qsizetype>(bgr.step), QImage::Format_BGR888).copy();
}

cv::Mat toBgr8(const cv::Mat& m) {
  cv::Mat c = m;
  if (c.depth() == CV_16U) c.convertTo(c, CV_8U, 1.0 / 257.0);
  cv::Mat out;
  if (c.channels() == 1) cv::cvtColor(c, out, cv::COLOR_GRAY2BGR);
  else if (c.channels() == 4) cv::cvtColor(c, out, cv::COLOR_BGRA2BGR);
  else out = c;
  return out;
}

/// The part of the photo shown around a region: room to see (and redraw) its edges.
cv::Rect displayArea(const cv::Rect& region, cv::Size photo) {
  const int m = std::max(24, std::max(region.width, region.height) / 10);
  const cv::Rect r(region.x - m, region.y - m, region.width + 2 * m, region.height + 2 * m);
  const cv::Rect a = r & cv::Rect(0, 0, photo.width, photo.height);
  return a.empty() ? cv::Rect(0, 0, photo.width, photo.height) : a;
}

constexpr int kSliderSteps = 2;  // slider units per L*

}  // namespace

// --- workers' results ---------------------------------------------------------------------

struct Prepared {
  std::uint64_t generation = 0;
  std::int64_t capture_id = 0;
  cv::Mat photo;            // whole capture, BGR
  cv::Rect region;          // clamped to the photo
  cv::Mat lightness;        // smoothed L* of region
  double auto_threshold = 50;
  cv::Mat overlay;          // when asked and extracted
  QString error;
};

struct Extracted {
  annotate::ExemplarOutcome outcome;
  cv::Mat overlay;
  QString error;  // the library could not be written (not an extraction failure)
  double seconds = 0;
};

/// Fits an image into the widget, keeping its aspect (the extraction overlay).
class OverlayView : public QWidget {
 public:
  explicit OverlayView(QWidget* parent = nullptr) : QWidget(parent) { setMinimumSize(200, 120); }
  void setImage(const QImage& img) {
    image_ = img;
    text_.clear();
    update();
  }
  void setText(const QString& t) {
    image_ = QImage();
    text_ = t;
    update();
  }
  const QImage& image() const { return image_; }

 protected:
  void paintEvent(QPaintEvent*) override {
    QPainter p(this);
    p.fillRect(rect(), QColor(48, 48, 52));
    if (image_.isNull()) {
      p.setPen(QColor(220, 220, 220));
      p.drawText(rect().adjusted(12, 12, -12, -12), Qt::AlignCenter | Qt::TextWordWrap, text_);
      return;
    }
    const double s = std::min(double(width()) / image_.width(), double(height()) / image_.height());
    const QSizeF sz(image_.width() * s, image_.height() * s);
    p.setRenderHint(QPainter::SmoothPixmapTransform);
    p.drawImage(QRectF(QPointF((width() - sz.width()) / 2, (height() - sz.height()) / 2), sz), image_);
  }

 private:
  QImage image_;
  QString text_;
};

/// One edit of the marks: the whole marks before and after. Consecutive threshold moves
/// merge into one step (a slider drag is one edit).
class MarksCommand : public QUndoCommand {
 public:
  MarksCommand(StudioWindow* w, Marks before, Marks after, const QString& text, int id)
      : QUndoCommand(text), w_(w), before_(std::move(before)), after_(std::move(after)), id_(id) {}
  void undo() override { w_->applyMarks(before_); }
  void redo() override { w_->applyMarks(after_); }
  int id() const override { return id_; }
  bool mergeWith(const QUndoCommand* other) override {
    if (other->id() != id_ || id_ < 0) return false;
    after_ = static_cast<const MarksCommand*>(other)->after_;
    return true;
  }

 private:
  StudioWindow* w_;
  Marks before_, after_;
  int id_;
};
constexpr int kThresholdCommand = 1;

// --- window -------------------------------------------------------------------------------

StudioWindow::StudioWindow(QWidget* parent) : QMainWindow(parent) {
  pool_.setMaxThreadCount(2);
  undo_ = new QUndoStack(this);
  buildUi();
  connect(undo_, &QUndoStack::cleanChanged, this, [this] { updateTitle(); updateControls(); });
  updateControls();
  updateTitle();
  resize(1400, 900);
  say(tr("Open a media library (File > Open library) to annotate its exemplars."));
}

StudioWindow::~StudioWindow() {
  // Workers post their results to this window: they must be done before it goes.
  pool_.waitForDone();
}

void StudioWindow::buildUi() {
  tree_ = new QTreeWidget;
  tree_->setColumnCount(3);
  tree_->setHeaderLabels({tr("Exemplar"), tr("Role"), tr("State")});
  tree_->header()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
  tree_->header()->setSectionResizeMode(1, QHeaderView::ResizeToContents);
  tree_->header()->setStretchLastSection(true);
  tree_->setMinimumWidth(300);
  connect(tree_, &QTreeWidget::currentItemChanged, this, &StudioWindow::onTreeSelection);

  view_ = new MarkView;
  overlay_ = new OverlayView;
  overlay_->setText(tr("Extract an exemplar to see what was derived: spine, samples, ribs, outline, u,v, "
                       "F/B/Ω/Ψ and the operators."));
  auto* centre = new QSplitter(Qt::Vertical);
  centre->addWidget(view_);
  centre->addWidget(overlay_);
  centre->setStretchFactor(0, 3);
  centre->setStretchFactor(1, 2);
  connect(view_, &MarkView::spineDrawn, this, [this](SpineTarget t, const runtime::Polyline& line) {
    Marks m = marks_;
    m.of(t) = line;
    editMarks(m, t == SpineTarget::Foreground ? tr("Draw spine") : tr("Draw background spine"));
  });
  connect(view_, &MarkView::spineEdited, this, [this](SpineTarget t, const runtime::Polyline& line) {
    Marks m = marks_;
    m.of(t) = line;
    editMarks(m, tr("Move spine point"));
  });
  connect(view_, &MarkView::regionDrawn, this, [this](const cv::Rect& r) {
    Marks m = marks_;
    m.region = r;
    editMarks(m, tr("Set region"));
  });

  // Right: the marks' controls.
  auto* panel = new QWidget;
  panel->setMinimumWidth(240);
  panel->setMaximumWidth(320);
  auto* pl = new QVBoxLayout(panel);
  info_ = new QLabel;
  info_->setWordWrap(true);
  info_->setTextFormat(Qt::PlainText);
  pl->addWidget(info_);

  auto* spine_box = new QGroupBox(tr("Spine"));
  auto* sl = new QVBoxLayout(spine_box);
  fg_button_ = new QRadioButton(tr("Foreground stroke"));
  bg_button_ = new QRadioButton(tr("Background stroke (pairs)"));
  fg_button_->setChecked(true);
  auto* group = new QButtonGroup(spine_box);
  group->addButton(fg_button_);
  group->addButton(bg_button_);
  connect(fg_button_, &QRadioButton::toggled, this, [this](bool on) { if (on) setTarget(SpineTarget::Foreground); });
  connect(bg_button_, &QRadioButton::toggled, this, [this](bool on) { if (on) setTarget(SpineTarget::Background); });
  reverse_button_ = new QPushButton(tr("Reverse direction"));
  connect(reverse_button_, &QPushButton::clicked, this, &StudioWindow::reverseSpine);
  suggest_button_ = new QPushButton(tr("Suggest spine"));
  suggest_button_->setToolTip(tr("A spine from the mask's skeleton (annotate::suggestSpine)"));
  connect(suggest_button_, &QPushButton::clicked, this, &StudioWindow::suggestSpine);
  sl->addWidget(fg_button_);
  sl->addWidget(bg_button_);
  sl->addWidget(reverse_button_);
  sl->addWidget(suggest_button_);
  pl->addWidget(spine_box);

  auto* mask_group = new QGroupBox(tr("Mask"));
  auto* ml = new QVBoxLayout(mask_group);
  auto_box_ = new QCheckBox(tr("Automatic threshold"));
  auto_box_->setChecked(true);
  connect(auto_box_, &QCheckBox::toggled, this, [this](bool on) {
    if (on) setThreshold(std::nullopt);
    else setThreshold(threshold());
  });
  threshold_slider_ = new QSlider(Qt::Horizontal);
  threshold_slider_->setRange(0, 100 * kSliderSteps);
  threshold_slider_->setToolTip(tr("Lightness threshold L* (pixels darker than it are stroke)"));
  connect(threshold_slider_, &QSlider::valueChanged, this, [this](int v) {
    if (!current_) return;
    const double t = double(v) / kSliderSteps;
    if (std::abs(t - threshold()) < 0.5 / kSliderSteps) return;  // echo of updateControls
    setThreshold(t);
  });
  threshold_label_ = new QLabel;
  mask_box_ = new QCheckBox(tr("Show mask"));
  mask_box_->setChecked(true);
  connect(mask_box_, &QCheckBox::toggled, view_, &MarkView::setMaskVisible);
  ml->addWidget(auto_box_);
  ml->addWidget(threshold_slider_);
  ml->addWidget(threshold_label_);
  ml->addWidget(mask_box_);
  pl->addWidget(mask_group);

  extract_button_ = new QPushButton(tr("Extract"));
  extract_button_->setToolTip(tr("Save the marks and extract this exemplar (Ctrl+E)"));
  connect(extract_button_, &QPushButton::clicked, this, &StudioWindow::extract);
  save_button_ = new QPushButton(tr("Save marks"));
  connect(save_button_, &QPushButton::clicked, this, &StudioWindow::save);
  busy_ = new QProgressBar;
  busy_->setRange(0, 0);
  busy_->setTextVisible(false);
  busy_->setVisible(false);
  result_ = new QLabel;
  result_->setWordWrap(true);
  result_->setTextFormat(Qt::PlainText);
  result_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  result_->setAlignment(Qt::AlignLeft | Qt::AlignTop);
  // Room for a long reason: a wrapped label in a splitter does not always grow by itself.
  result_->setMinimumHeight(6 * result_->fontMetrics().lineSpacing());
  pl->addWidget(extract_button_);
  pl->addWidget(save_button_);
  pl->addWidget(busy_);
  pl->addWidget(result_);
  pl->addStretch(1);

  auto* split = new QSplitter(Qt::Horizontal);
  split->addWidget(tree_);
  split->addWidget(centre);
  split->addWidget(panel);
  split->setStretchFactor(0, 0);
  split->setStretchFactor(1, 1);
  split->setStretchFactor(2, 0);
  split->setSizes({330, 840, 260});
  setCentralWidget(split);

  // Menus and tool bar.
  auto* open = new QAction(tr("&Open library..."), this);
  open->setShortcut(QKeySequence::Open);
  connect(open, &QAction::triggered, this, &StudioWindow::openLibraryDialog);
  save_action_ = new QAction(tr("&Save marks"), this);
  save_action_->setShortcut(QKeySequence::Save);
  connect(save_action_, &QAction::triggered, this, &StudioWindow::save);
  extract_action_ = new QAction(tr("&Extract exemplar"), this);
  extract_action_->setShortcut(QKeySequence(tr("Ctrl+E")));
  connect(extract_action_, &QAction::triggered, this, &StudioWindow::extract);
  auto* quit = new QAction(tr("&Quit"), this);
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(open);
  file->addAction(save_action_);
  file->addAction(extract_action_);
  file->addSeparator();
  file->addAction(quit);

  QAction* undo = undo_->createUndoAction(this, tr("&Undo"));
  undo->setShortcut(QKeySequence::Undo);
  QAction* redo = undo_->createRedoAction(this, tr("&Redo"));
  redo->setShortcut(QKeySequence::Redo);
  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  edit->addAction(undo);
  edit->addAction(redo);

  auto* tools = new QActionGroup(this);
  draw_action_ = new QAction(tr("&Draw spine"), tools);
  draw_action_->setShortcut(QKeySequence(tr("D")));
  draw_action_->setToolTip(tr("Drag along the stroke from its start to its end (D)"));
  move_action_ = new QAction(tr("&Move points"), tools);
  move_action_->setShortcut(QKeySequence(tr("M")));
  move_action_->setToolTip(tr("Drag a spine point (M)"));
  region_action_ = new QAction(tr("&Region"), tools);
  region_action_->setShortcut(QKeySequence(tr("R")));
  region_action_->setToolTip(tr("Drag the exemplar's rectangle (R)"));
  for (QAction* a : {draw_action_, move_action_, region_action_}) a->setCheckable(true);
  draw_action_->setChecked(true);
  connect(draw_action_, &QAction::triggered, this, [this] { setTool(MarkTool::DrawSpine); });
  connect(move_action_, &QAction::triggered, this, [this] { setTool(MarkTool::MovePoints); });
  connect(region_action_, &QAction::triggered, this, [this] { setTool(MarkTool::Region); });
  auto* fit = new QAction(tr("&Fit"), this);
  fit->setShortcut(QKeySequence(tr("F")));
  connect(fit, &QAction::triggered, view_, &MarkView::fit);
  auto* zin = new QAction(tr("Zoom &in"), this);
  zin->setShortcut(QKeySequence::ZoomIn);
  connect(zin, &QAction::triggered, this, [this] { view_->zoomBy(1.25, QPointF(view_->width() / 2.0, view_->height() / 2.0)); });
  auto* zout = new QAction(tr("Zoom &out"), this);
  zout->setShortcut(QKeySequence::ZoomOut);
  connect(zout, &QAction::triggered, this, [this] { view_->zoomBy(0.8, QPointF(view_->width() / 2.0, view_->height() / 2.0)); });
  QMenu* marks = menuBar()->addMenu(tr("&Marks"));
  marks->addActions(tools->actions());
  QMenu* viewm = menuBar()->addMenu(tr("&View"));
  viewm->addAction(fit);
  viewm->addAction(zin);
  viewm->addAction(zout);

  auto* bar = addToolBar(tr("Marks"));
  bar->setObjectName(QStringLiteral("marks"));
  bar->addAction(open);
  bar->addAction(save_action_);
  bar->addSeparator();
  bar->addActions(tools->actions());
  bar->addSeparator();
  bar->addAction(undo);
  bar->addAction(redo);
  bar->addSeparator();
  bar->addAction(fit);
  bar->addAction(zin);
  bar->addAction(zout);
  bar->addSeparator();
  bar->addAction(extract_action_);
}

void StudioWindow::say(const QString& text, bool error) {
  last_message_ = text;
  statusBar()->showMessage(text);
  statusBar()->setStyleSheet(error ? QStringLiteral("color: #b00000") : QString());
}

QString StudioWindow::libraryFile() const { return lib_ ? q(lib_->file().string()) : QString(); }

void StudioWindow::openLibraryDialog() {
  const QString f = QFileDialog::getOpenFileName(this, tr("Open media library"), QString(),
                                                 tr("RealBrush libraries (*.rblib);;All files (*)"));
  if (!f.isEmpty()) openLibrary(f);
}

bool StudioWindow::openLibrary(const QString& file) {
  if (extracting_) {
    say(tr("Wait for the extraction to finish before opening another library."), true);
    return false;
  }
  if (!confirmLeave(tr("opening another library"))) return false;
  QElapsedTimer t;
  t.start();
  try {
    db::Library lib = db::Library::open(fs::path(file.toStdString()));
    lib_.emplace(std::move(lib));
  } catch (const std::exception& e) {
    say(tr("Cannot open %1: %2").arg(file, q(e.what())), true);
    if (isVisible()) QMessageBox::warning(this, tr("Open library"), last_message_);
    return false;
  }
  ++generation_;  // results for the old library's exemplar are stale
  current_.reset();
  marks_ = Marks{};
  undo_->clear();
  photo_capture_ = -1;
  photo_ = cv::Mat();
  lightness_ = cv::Mat();
  view_->clearPhoto();
  view_->setMarks(marks_);
  overlay_->setText(tr("Choose an exemplar on the left."));
  result_->clear();
  fillTree();
  say(tr("Opened %1 (%2 ms).").arg(QFileInfo(file).fileName()).arg(t.elapsed()));
  updateControls();
  updateTitle();
  return true;
}

void StudioWindow::fillTree() {
  reverting_selection_ = true;
  tree_->clear();
  int count = 0;
  for (const auto& m : lib_->media()) {
    auto* mi = new QTreeWidgetItem(tree_, {q(m.name)});
    mi->setFlags(Qt::ItemIsEnabled);
    mi->setToolTip(0, q(m.description));
    for (const auto& e : lib_->exemplars(m.id)) {
      auto* ei = new QTreeWidgetItem(mi);
      ei->setData(0, Qt::UserRole, QVariant::fromValue<qlonglong>(e.id));
      ++count;
      (void)ei;
      updateTreeItem(e);
    }
    mi->setText(2, tr("%1").arg(mi->childCount()));
    mi->setExpanded(true);
  }
  reverting_selection_ = false;
  (void)count;
}

QTreeWidgetItem* StudioWindow::itemFor(std::int64_t id) const {
  for (int i = 0; i < tree_->topLevelItemCount(); ++i) {
    QTreeWidgetItem* m = tree_->topLevelItem(i);
    for (int j = 0; j < m->childCount(); ++j)
      if (m->child(j)->data(0, Qt::UserRole).toLongLong() == id) return m->child(j);
  }
  return nullptr;
}

void StudioWindow::updateTreeItem(const db::Exemplar& e) {
  QTreeWidgetItem* it = itemFor(e.id);
  if (!it) return;
  it->setText(0, q(e.name));
  it->setText(1, q(db::toString(e.role)));
  it->setText(2, q(db::toString(e.state)));
  const QString tip = e.state == db::ExemplarState::Failed ? tr("failed: %1").arg(q(e.failure_reason))
                                                           : q(db::toString(e.state));
  for (int c = 0; c < 3; ++c) {
    it->setToolTip(c, tip);
    it->setForeground(c, e.state == db::ExemplarState::Failed ? QBrush(QColor(180, 0, 0)) : QBrush());
  }
}

std::optional<std::int64_t> StudioWindow::findExemplar(const QString& medium, const QString& name) const {
  if (!lib_) return std::nullopt;
  const auto m = lib_->findMedium(medium.toStdString());
  if (!m) return std::nullopt;
  const auto e = lib_->findExemplar(m->id, name.toStdString());
  if (!e) return std::nullopt;
  return e->id;
}

void StudioWindow::onTreeSelection(QTreeWidgetItem* now, QTreeWidgetItem* before) {
  if (reverting_selection_ || !now) return;
  const QVariant id = now->data(0, Qt::UserRole);
  if (!id.isValid()) return;
  if (current_ && id.toLongLong() == current_->id) return;
  if (!selectExemplar(id.toLongLong())) {
    // Cancelled: the tree shows the exemplar still being edited.
    reverting_selection_ = true;
    tree_->setCurrentItem(current_ ? itemFor(current_->id) : before);
    reverting_selection_ = false;
  }
}

bool StudioWindow::confirmLeave(const QString& doing) {
  if (!dirty()) return true;
  QMessageBox box(QMessageBox::Question, tr("Unsaved marks"),
                  tr("The marks of '%1' have changed. Save them before %2?").arg(q(current_->name), doing),
                  QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, this);
  box.setObjectName(QStringLiteral("unsavedChanges"));
  box.setDefaultButton(QMessageBox::Save);
  const int answer = box.exec();
  if (answer == QMessageBox::Save) return save();
  return answer == QMessageBox::Discard;
}

bool StudioWindow::selectExemplar(std::int64_t id) {
  if (!lib_ || extracting_) return false;
  if (current_ && current_->id == id) return true;
  std::optional<db::Exemplar> e;
  try {
    e = lib_->exemplar(id);
  } catch (const std::exception& ex) {
    say(q(ex.what()), true);
    return false;
  }
  if (!confirmLeave(tr("switching to '%1'").arg(q(e->name)))) return false;
  current_ = std::move(e);
  marks_ = marksOf(current_->annotation);
  undo_->clear();
  view_->clearPhoto();
  view_->setPair(current_->role != db::Role::Shape);
  view_->setMarks(marks_);
  setTarget(SpineTarget::Foreground);
  overlay_->setText(current_->state == db::ExemplarState::Failed
                        ? tr("Extraction failed: %1").arg(q(current_->failure_reason))
                        : current_->state == db::ExemplarState::Extracted ? tr("Loading the overlay...")
                                                                          : tr("Not extracted yet."));
  result_->setText(current_->state == db::ExemplarState::Failed ? tr("Failed: %1").arg(q(current_->failure_reason))
                                                               : QString());
  result_->setStyleSheet(QStringLiteral("color: #b00000"));
  {
    reverting_selection_ = true;
    tree_->setCurrentItem(itemFor(id));
    reverting_selection_ = false;
  }
  startPrepare(current_->state == db::ExemplarState::Extracted);
  updateControls();
  updateTitle();
  return true;
}

void StudioWindow::startPrepare(bool with_overlay) {
  auto in = std::make_shared<Prepared>();
  in->generation = ++generation_;
  in->capture_id = current_->capture_id;
  in->region = marks_.region;
  if (photo_capture_ == current_->capture_id) in->photo = photo_;
  const fs::path file = lib_->file();
  const std::int64_t ex_id = current_->id;
  loading_ = true;
  updateControls();
  if (!prepare_watch_) {
    prepare_watch_ = new QFutureWatcher<std::shared_ptr<Prepared>>(this);
    connect(prepare_watch_, &QFutureWatcherBase::finished, this, &StudioWindow::onPrepared);
  }
  prepare_watch_->setFuture(QtConcurrent::run(&pool_, [in, file, ex_id, with_overlay] {
    try {
      // Its own read-only connection: a Library is used by one thread at a time.
      std::optional<db::Library> lib;
      if (in->photo.empty() || with_overlay) lib.emplace(db::Library::open(file, db::OpenMode::ReadOnly));
      if (in->photo.empty()) in->photo = toBgr8(lib->decodeCapture(in->capture_id));
      in->region &= cv::Rect(0, 0, in->photo.cols, in->photo.rows);
      if (in->region.width >= 8 && in->region.height >= 8) {
        in->lightness = smoothedLightness(in->photo, in->region);
        in->auto_threshold = studio::autoThreshold(in->lightness);
      }
      if (with_overlay) in->overlay = annotate::renderOverlay(*lib, ex_id);
    } catch (const std::exception& e) {
      in->error = QString::fromStdString(e.what());
    }
    return in;
  }));
}

void StudioWindow::onPrepared() {
  const std::shared_ptr<Prepared> r = prepare_watch_->result();
  if (!r || r->generation != generation_ || !current_) return;
  loading_ = false;
  if (!r->photo.empty()) {
    const bool new_photo = photo_capture_ != r->capture_id || photo_.data != r->photo.data;
    photo_capture_ = r->capture_id;
    photo_ = r->photo;
    const cv::Rect area = displayArea(marks_.region, photo_.size());
    (void)new_photo;
    view_->setPhoto(photo_(area), area.tl());
  }
  lightness_region_ = r->region;
  lightness_ = r->lightness;
  auto_threshold_ = r->auto_threshold;
  if (!r->overlay.empty()) overlay_->setImage(toImage(r->overlay));
  if (!r->error.isEmpty()) say(tr("%1: %2").arg(q(current_->name), r->error), true);
  else say(tr("%1 (%2, %3)").arg(q(current_->name), q(db::toString(current_->role)), q(db::toString(current_->state))));
  refreshMask();
  updateControls();
  emit exemplarReady();
}

void StudioWindow::refreshMask() {
  if (lightness_.empty() || lightness_region_ != (marks_.region & cv::Rect(0, 0, photo_.cols, photo_.rows))) {
    view_->setMask(cv::Mat(), {0, 0});
    return;
  }
  view_->setMask(thresholdMask(lightness_, threshold()), lightness_region_.tl());
}

double StudioWindow::threshold() const { return marks_.mask_threshold.value_or(auto_threshold_); }

bool StudioWindow::dirty() const { return current_ && !undo_->isClean(); }

const QImage& StudioWindow::overlay() const { return overlay_->image(); }

QString StudioWindow::resultText() const { return result_->text(); }

void StudioWindow::editMarks(const Marks& m, const QString& what) {
  if (!current_ || extracting_ || m == marks_) return;
  const bool threshold_only = m.region == marks_.region && m.spine == marks_.spine &&
                              m.background_spine == marks_.background_spine;
  undo_->push(new MarksCommand(this, marks_, m, what, threshold_only ? kThresholdCommand : -1));
}

void StudioWindow::applyMarks(const Marks& m) {
  const bool region_changed = m.region != marks_.region;
  marks_ = m;
  view_->setMarks(marks_);
  if (region_changed && current_) startPrepare(false);  // new crop: new lightness
  refreshMask();
  updateControls();
  updateTitle();
}

void StudioWindow::setTarget(SpineTarget t) {
  if (t == SpineTarget::Background && (!current_ || current_->role == db::Role::Shape)) t = SpineTarget::Foreground;
  view_->setTarget(t);
  const QSignalBlocker b1(fg_button_), b2(bg_button_);
  fg_button_->setChecked(t == SpineTarget::Foreground);
  bg_button_->setChecked(t == SpineTarget::Background);
}

void StudioWindow::setTool(MarkTool t) {
  view_->setTool(t);
  draw_action_->setChecked(t == MarkTool::DrawSpine);
  move_action_->setChecked(t == MarkTool::MovePoints);
  region_action_->setChecked(t == MarkTool::Region);
}

void StudioWindow::setThreshold(std::optional<double> l_star) {
  Marks m = marks_;
  if (l_star) l_star = std::clamp(*l_star, 0.0, 100.0);
  m.mask_threshold = l_star;
  editMarks(m, l_star ? tr("Set threshold") : tr("Automatic threshold"));
}

void StudioWindow::reverseSpine() {
  Marks m = marks_;
  auto& line = m.of(view_->target());
  if (line.size() < 2) return;
  std::reverse(line.begin(), line.end());
  editMarks(m, tr("Reverse spine"));
}

void StudioWindow::suggestSpine() {
  if (!current_ || lightness_.empty()) return;
  const SpineTarget t = view_->target();
  const cv::Point2f o(lightness_region_.tl());
  runtime::Polyline local = marks_.of(t);
  for (auto& p : local) p -= o;
  // A pair's F or B, when extraction derived them, is the stroke itself; otherwise the
  // thresholded paint under the current spine (or the largest piece) stands in.
  cv::Mat stroke;
  if (current_->role != db::Role::Shape && current_->state == db::ExemplarState::Extracted &&
      lightness_region_ == current_->annotation.region) {
    try {
      stroke = lib_->derivedImage(current_->id, t == SpineTarget::Foreground ? runtime::derived::kForegroundMask
                                                                             : runtime::derived::kBackgroundMask);
      if (stroke.size() != lightness_.size()) stroke = cv::Mat();
    } catch (const std::exception&) {
      stroke = cv::Mat();
    }
  }
  if (stroke.empty()) stroke = strokeUnder(thresholdMask(lightness_, threshold()), local);
  try {
    std::optional<cv::Point2f> hint;
    if (!local.empty()) hint = local.front();
    runtime::Polyline line = annotate::suggestSpine(stroke, hint);
    if (line.size() < 2) throw annotate::ExtractError("no spine found in the mask");
    for (auto& p : line) p += o;
    Marks m = marks_;
    m.of(t) = line;
    editMarks(m, tr("Suggest spine"));
    say(tr("Suggested a spine of %1 points from the mask.").arg(line.size()));
  } catch (const std::exception& e) {
    say(tr("No spine suggested: %1").arg(q(e.what())), true);
  }
}

bool StudioWindow::save() {
  if (!current_ || !lib_ || extracting_) return false;
  try {
    const db::Annotation a = withMarks(current_->annotation, marks_);
    lib_->updateAnnotation(current_->id, a);  // one transaction
    current_->annotation = a;
  } catch (const std::exception& e) {
    say(tr("Not saved: %1").arg(q(e.what())), true);
    if (isVisible()) QMessageBox::warning(this, tr("Save marks"), last_message_);
    return false;
  }
  undo_->setClean();
  // The library dropped what was derived from the old marks (db::Library::updateAnnotation).
  const bool was_derived = current_->state != db::ExemplarState::Annotated;
  current_->state = db::ExemplarState::Annotated;
  current_->failure_reason.clear();
  updateTreeItem(*current_);
  say(was_derived ? tr("Saved the marks of %1; Extract to derive from them (the earlier extraction was dropped).")
                        .arg(q(current_->name))
                  : tr("Saved the marks of %1.").arg(q(current_->name)));
  return true;
}

void StudioWindow::extract() {
  if (!current_ || !lib_ || extracting_ || loading_) return;
  const db::Annotation a = withMarks(current_->annotation, marks_);
  const fs::path file = lib_->file();
  const std::int64_t id = current_->id;
  annotate::ExemplarFilter filter;
  filter.medium = lib_->medium(current_->medium_id).name;
  filter.exemplar = current_->name;
  extracting_ = true;
  view_->setEditable(false);
  result_->clear();
  say(tr("Extracting %1...").arg(q(current_->name)));
  updateControls();
  if (!extract_watch_) {
    extract_watch_ = new QFutureWatcher<std::shared_ptr<Extracted>>(this);
    connect(extract_watch_, &QFutureWatcherBase::finished, this, &StudioWindow::onExtracted);
  }
  extract_watch_->setFuture(QtConcurrent::run(&pool_, [file, id, a, filter] {
    auto r = std::make_shared<Extracted>();
    const auto t0 = std::chrono::steady_clock::now();
    try {
      db::Library lib = db::Library::open(file);
      // The marks and what is derived from them commit together: the CLI's code path
      // (extractLibrary marks the exemplar failed with the reason, as rb-annotate does).
      lib.transaction([&] {
        lib.updateAnnotation(id, a);
        const auto report = annotate::extractLibrary(lib, filter);
        for (const auto& o : report.outcomes)
          if (o.id == id) r->outcome = o;
      });
      if (r->outcome.extracted) r->overlay = annotate::renderOverlay(lib, id);
    } catch (const std::exception& e) {
      r->error = QString::fromStdString(e.what());
    }
    r->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }));
}

void StudioWindow::onExtracted() {
  const std::shared_ptr<Extracted> r = extract_watch_->result();
  extracting_ = false;
  view_->setEditable(true);
  last_extract_s_ = r->seconds;
  bool ok = false;
  if (!r->error.isEmpty()) {
    say(tr("%1: not extracted: %2").arg(q(current_->name), r->error), true);
    result_->setText(tr("Not extracted: %1").arg(r->error));
  } else {
    try {
      current_ = lib_->exemplar(current_->id);
    } catch (const std::exception& e) {
      say(q(e.what()), true);
    }
    undo_->setClean();  // the marks are in the library now
    updateTreeItem(*current_);
    ok = r->outcome.extracted;
    if (ok) {
      overlay_->setImage(toImage(r->overlay));
      result_->clear();
      say(tr("Extracted %1 in %2 s.").arg(q(current_->name)).arg(r->seconds, 0, 'f', 2));
    } else {
      overlay_->setText(tr("Extraction failed: %1").arg(q(r->outcome.reason)));
      result_->setText(tr("Failed: %1").arg(q(r->outcome.reason)));
      say(tr("%1: extraction failed: %2").arg(q(current_->name), q(r->outcome.reason)), true);
    }
  }
  result_->setStyleSheet(QStringLiteral("color: #b00000"));
  updateControls();
  updateTitle();
  emit extractionFinished(ok);
}

void StudioWindow::updateControls() {
  const bool have = current_.has_value();
  const bool idle = have && !extracting_;
  const bool pair = have && current_->role != db::Role::Shape;
  bg_button_->setEnabled(pair && idle);
  fg_button_->setEnabled(idle);
  reverse_button_->setEnabled(idle);
  suggest_button_->setEnabled(idle && !lightness_.empty());
  auto_box_->setEnabled(idle);
  threshold_slider_->setEnabled(idle);
  extract_button_->setEnabled(idle && !loading_);
  extract_action_->setEnabled(idle && !loading_);
  save_button_->setEnabled(idle && dirty());
  save_action_->setEnabled(idle && dirty());
  tree_->setEnabled(!extracting_);
  busy_->setVisible(extracting_ || loading_);
  {
    const QSignalBlocker b1(threshold_slider_), b2(auto_box_);
    threshold_slider_->setValue(static_cast<int>(std::lround(threshold() * kSliderSteps)));
    auto_box_->setChecked(!marks_.mask_threshold.has_value());
  }
  threshold_label_->setText(have ? tr("L* %1 (%2; automatic %3)")
                                       .arg(threshold(), 0, 'f', 1)
                                       .arg(marks_.mask_threshold ? tr("set") : tr("automatic"))
                                       .arg(auto_threshold_, 0, 'f', 1)
                                 : QString());
  if (have) {
    const cv::Rect& r = marks_.region;
    info_->setText(tr("%1\nrole %2, %3\nregion %4,%5 %6x%7\nspine %8 points%9")
                       .arg(q(current_->name), q(db::toString(current_->role)), q(db::toString(current_->state)))
                       .arg(r.x).arg(r.y).arg(r.width).arg(r.height)
                       .arg(marks_.spine.size())
                       .arg(pair ? tr(", background spine %1 points").arg(marks_.background_spine.size()) : QString()));
  } else {
    info_->setText(lib_ ? tr("Choose an exemplar.") : tr("No library open."));
  }
}

void StudioWindow::updateTitle() {
  QString t = QStringLiteral("rb-annotate-studio");
  if (lib_) t += QStringLiteral(" — ") + QFileInfo(libraryFile()).fileName();
  if (current_) t += QStringLiteral(" — ") + q(current_->name);
  setWindowTitle(t + QStringLiteral("[*]"));
  setWindowModified(dirty());
}

void StudioWindow::closeEvent(QCloseEvent* e) {
  if (extracting_) pool_.waitForDone();  // the extraction commits or rolls back first
  if (!confirmLeave(tr("closing"))) {
    e->ignore();
    return;
  }
  e->accept();
}

}  // namespace realbrush::studio
