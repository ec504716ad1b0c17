#include "realbrush/app/main_window.hpp"

#include <algorithm>
#include <cmath>

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QCheckBox>
#include <QColorDialog>
#include <QComboBox>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QFileInfo>
#include <QIcon>
#include <QKeySequence>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QPixmap>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QStandardItemModel>
#include <QStatusBar>
#include <QToolBar>
#include <QtConcurrent/QtConcurrentRun>

#include <opencv2/imgproc.hpp>

#include "realbrush/app/canvas_view.hpp"

namespace fs = std::filesystem;

namespace realbrush::app {

namespace {

QString q(const std::string& s) { return QString::fromStdString(s); }
fs::path toPath(const QString& s) { return fs::path(s.toStdString()); }

QImage toImage(const cv::Mat& bgr) {
  return QImage(bgr.data, bgr.cols, bgr.rows, static_cast<qsizetype>(bgr.step), QImage::Format_BGR888).copy();
}

}  // namespace

MainWindow::MainWindow(cv::Size canvas_size, Background background, QWidget* parent) : QMainWindow(parent) {
  session_ = std::make_unique<PaintSession>(canvas_size, std::move(background));
  buildUi();
  refreshAll();
  updateControls();
  // Room for the canvas 1:1 (scrolling beyond a screenful) and the whole tool bar.
  const QSize bar = findChild<QToolBar*>("brush")->sizeHint();
  resize(std::clamp(view_->width() + 40, bar.width() + 20, 1600),
         std::min(view_->height() + bar.height() + menuBar()->sizeHint().height() + statusBar()->sizeHint().height() + 40,
                  1100));
  say(tr("Open a media library (File > Open library) to paint."));
}

MainWindow::~MainWindow() {
  // The loader posts progress to this window: it must be done before the window goes.
  if (watcher_) watcher_->waitForFinished();
}

void MainWindow::buildUi() {
  setWindowTitle(tr("RealBrush"));
  view_ = new CanvasView;
  scroll_ = new QScrollArea;
  scroll_->setWidget(view_);
  scroll_->setAlignment(Qt::AlignCenter);
  scroll_->setBackgroundRole(QPalette::Dark);
  setCentralWidget(scroll_);
  connect(view_, &CanvasView::strokeDrawn, this, &MainWindow::onStroke);
  connect(view_, &CanvasView::zoomChanged, this, &MainWindow::showZoom);

  // Actions.
  auto* open_lib = new QAction(tr("Open &library..."), this);
  open_lib->setShortcut(QKeySequence(tr("Ctrl+L")));
  connect(open_lib, &QAction::triggered, this, &MainWindow::openLibraryDialog);
  auto* open_session = new QAction(tr("&Open session..."), this);
  open_session->setShortcut(QKeySequence::Open);
  connect(open_session, &QAction::triggered, this, &MainWindow::openSessionDialog);
  auto* save_session = new QAction(tr("&Save session..."), this);
  save_session->setShortcut(QKeySequence::Save);
  connect(save_session, &QAction::triggered, this, &MainWindow::saveSessionDialog);
  auto* save_png = new QAction(tr("&Export PNG..."), this);
  save_png->setShortcut(QKeySequence(tr("Ctrl+E")));
  connect(save_png, &QAction::triggered, this, &MainWindow::savePngDialog);
  auto* quit = new QAction(tr("&Quit"), this);
  quit->setShortcut(QKeySequence::Quit);
  connect(quit, &QAction::triggered, this, &QWidget::close);

  undo_action_ = new QAction(tr("&Undo"), this);
  undo_action_->setShortcut(QKeySequence::Undo);
  connect(undo_action_, &QAction::triggered, this, &MainWindow::undo);
  redo_action_ = new QAction(tr("&Redo"), this);
  redo_action_->setShortcut(QKeySequence::Redo);
  connect(redo_action_, &QAction::triggered, this, &MainWindow::redo);
  clear_action_ = new QAction(tr("&Clear"), this);
  connect(clear_action_, &QAction::triggered, this, &MainWindow::clearCanvas);
  dry_action_ = new QAction(tr("Let &dry"), this);
  dry_action_->setShortcut(QKeySequence(tr("Ctrl+D")));
  dry_action_->setToolTip(tr("The paint so far dries: later strokes paint over it without smearing it, "
                             "and the finger no longer moves it (Ctrl+D)"));
  connect(dry_action_, &QAction::triggered, this, &MainWindow::dryCanvas);

  auto* tools = new QActionGroup(this);
  paint_action_ = new QAction(tr("&Paint"), tools);
  paint_action_->setCheckable(true);
  paint_action_->setChecked(true);
  paint_action_->setShortcut(QKeySequence(tr("B")));
  paint_action_->setToolTip(tr("Paint with the chosen medium (B)"));
  smudge_action_ = new QAction(tr("S&mudge"), tools);
  smudge_action_->setCheckable(true);
  smudge_action_->setShortcut(QKeySequence(tr("F")));
  smudge_action_->setToolTip(tr("Smudge with a finger: no pigment, carries the paint along (F)"));
  connect(paint_action_, &QAction::triggered, this, [this] { selectTool(Tool::Paint); });
  connect(smudge_action_, &QAction::triggered, this, [this] { selectTool(Tool::Smudge); });

  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(open_lib);
  file->addAction(open_session);
  file->addAction(save_session);
  file->addAction(save_png);
  file->addSeparator();
  file->addAction(quit);
  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  edit->addAction(undo_action_);
  edit->addAction(redo_action_);
  edit->addSeparator();
  edit->addAction(dry_action_);
  edit->addAction(clear_action_);
  // View: zoom (Ctrl+wheel and a trackpad pinch zoom about the cursor; CanvasView).
  auto* zoom_in = new QAction(tr("Zoom &in"), this);
  zoom_in->setShortcuts({QKeySequence(tr("Ctrl++")), QKeySequence(tr("Ctrl+="))});
  connect(zoom_in, &QAction::triggered, view_, &CanvasView::zoomIn);
  auto* zoom_out = new QAction(tr("Zoom &out"), this);
  zoom_out->setShortcut(QKeySequence(tr("Ctrl+-")));
  connect(zoom_out, &QAction::triggered, view_, &CanvasView::zoomOut);
  auto* actual = new QAction(tr("&Actual size"), this);
  actual->setShortcut(QKeySequence(tr("Ctrl+0")));
  connect(actual, &QAction::triggered, view_, &CanvasView::actualSize);
  auto* fit = new QAction(tr("&Fit to window"), this);
  fit->setShortcut(QKeySequence(tr("Ctrl+9")));
  connect(fit, &QAction::triggered, view_, &CanvasView::fitToWindow);
  QMenu* tool_menu = menuBar()->addMenu(tr("&Tools"));
  tool_menu->addAction(paint_action_);
  tool_menu->addAction(smudge_action_);
  QMenu* view_menu = menuBar()->addMenu(tr("&View"));
  for (QAction* a : {zoom_in, zoom_out, actual, fit}) {
    a->setShortcutContext(Qt::WindowShortcut);
    view_menu->addAction(a);
    addAction(a);  // shortcuts work with the menu bar hidden too
  }

  // Tool bar: tool, medium, colour, width, smear.
  QToolBar* bar = addToolBar(tr("Brush"));
  bar->setObjectName("brush");
  bar->setMovable(false);
  bar->addAction(paint_action_);
  bar->addAction(smudge_action_);
  bar->addSeparator();
  bar->addWidget(new QLabel(tr(" Medium ")));
  medium_box_ = new QComboBox;
  medium_box_->setMinimumContentsLength(10);
  medium_box_->setToolTip(tr("The library's media; greyed out ones have no usable exemplars"));
  bar->addWidget(medium_box_);
  connect(medium_box_, &QComboBox::currentIndexChanged, this, [this](int i) {
    if (i < 0) return;
    const std::string name = medium_box_->itemText(i).toStdString();
    for (const MediumInfo& m : media_) {
      if (m.name == name && m.usable && m.typical_width > 0)
        width_box_->setValue(static_cast<int>(std::lround(m.typical_width)));
    }
    updateControls();
  });
  bar->addWidget(new QLabel(tr("  Colour ")));
  colour_button_ = new QPushButton;
  colour_button_->setToolTip(tr("Paint colour"));
  connect(colour_button_, &QPushButton::clicked, this, &MainWindow::chooseColour);
  bar->addWidget(colour_button_);
  bar->addWidget(new QLabel(tr("  Width ")));
  width_box_ = new QSpinBox;
  width_box_->setRange(2, 400);
  width_box_->setValue(30);
  width_box_->setSuffix(tr(" px"));
  width_box_->setToolTip(tr("Base width; a tablet's pressure scales it by 0.2 + 0.8 pressure"));
  connect(width_box_, &QSpinBox::valueChanged, this, [this] { updatePreview(); });
  bar->addWidget(width_box_);
  bar->addWidget(new QLabel(tr("  ")));
  smear_box_ = new QCheckBox(tr("Smear"));
  smear_box_->setChecked(true);
  smear_box_->setToolTip(tr("Paint drags the wet paint it crosses along (media with smear exemplars)"));
  bar->addWidget(smear_box_);
  bar->addSeparator();
  bar->addAction(undo_action_);
  bar->addAction(redo_action_);
  bar->addAction(dry_action_);
  bar->addAction(clear_action_);

  zoom_label_ = new QLabel;
  zoom_label_->setObjectName("zoom");
  zoom_label_->setToolTip(tr("Zoom: Ctrl+wheel, Ctrl++ / Ctrl+-, Ctrl+0 actual size, Ctrl+9 fit to window"));
  statusBar()->addPermanentWidget(zoom_label_);
  showZoom(view_->zoom());
  library_label_ = new QLabel(tr("no library"));
  statusBar()->addPermanentWidget(library_label_);
  progress_ = new QProgressBar;
  progress_->setMaximumWidth(180);
  progress_->setVisible(false);
  statusBar()->addPermanentWidget(progress_);

  setColour(colour_);
}

void MainWindow::say(const QString& text, bool error) {
  last_message_ = text;
  statusBar()->showMessage(text, error ? 15000 : 8000);
}

void MainWindow::showError(const QString& title, const QString& text) {
  say(text, true);
  // Not modal: the app stays usable, and tests are not blocked by a dialog.
  auto* box = new QMessageBox(QMessageBox::Warning, title, text, QMessageBox::Ok, this);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->setObjectName("errorBox");
  box->setModal(false);
  box->show();
}

void MainWindow::refreshAll() {
  view_->setImage(toImage(session_->canvas().toBgr()));
}

void MainWindow::refreshRect(const cv::Rect& r0) {
  const cv::Rect r = r0 & cv::Rect(0, 0, session_->size().width, session_->size().height);
  if (r.empty()) return;
  // The same conversion as TiledCanvas::toBgr, for the stroke's rectangle only.
  cv::Mat lab, coverage, bgr, bgr8;
  session_->canvas().read(r, lab, coverage);
  cv::cvtColor(lab, bgr, cv::COLOR_Lab2BGR);
  bgr.convertTo(bgr8, CV_8UC3, 255.0);
  QImage& img = view_->image();
  for (int y = 0; y < r.height; ++y) {
    uchar* dst = img.scanLine(r.y + y) + 3 * r.x;
    const uchar* src = bgr8.ptr<uchar>(y);
    const uchar* c = coverage.ptr<uchar>(y);
    for (int x = 0; x < r.width; ++x) {
      if (c[x]) std::copy(src + 3 * x, src + 3 * x + 3, dst + 3 * x);
    }
  }
  view_->canvasChanged(QRect(r.x, r.y, r.width, r.height), true);  // now: the latency counts the repaint
}

void MainWindow::showZoom(double zoom) {
  const double pct = zoom * 100;
  // 33.3%, 12.5%; whole numbers without a decimal.
  zoom_label_->setText(std::abs(pct - std::round(pct)) < 0.05 ? tr("%1%").arg(std::lround(pct))
                                                              : tr("%1%").arg(pct, 0, 'f', 1));
}

void MainWindow::updateControls() {
  const bool have = session_->hasLibrary() && medium_box_->count() > 0;
  view_->setPaintingEnabled(have);
  undo_action_->setEnabled(session_->canUndo());
  redo_action_->setEnabled(session_->canRedo());
  clear_action_->setEnabled(session_->strokeCount() > 0 || session_->canUndo());
  dry_action_->setEnabled(session_->strokeCount() > 0 || !session_->background().photo.empty());
  colour_button_->setEnabled(tool_ == Tool::Paint);
  smear_box_->setEnabled(tool_ == Tool::Paint);
  updatePreview();
}

void MainWindow::updatePreview() {
  view_->setPreview(tool_ == Tool::Paint ? colour_ : QColor(90, 90, 90), width_box_->value());
}

void MainWindow::selectTool(Tool tool) {
  tool_ = tool;
  paint_action_->setChecked(tool == Tool::Paint);
  smudge_action_->setChecked(tool == Tool::Smudge);
  updateControls();
  say(tool == Tool::Paint ? tr("Paint") : tr("Smudge: drag a finger through the paint"));
}

bool MainWindow::setMedium(const QString& name) {
  const int i = medium_box_->findText(name);
  if (i < 0) return false;
  medium_box_->setCurrentIndex(i);
  return true;
}

QString MainWindow::medium() const { return medium_box_->currentText(); }

void MainWindow::setColour(const QColor& c) {
  if (!c.isValid()) return;
  colour_ = c;
  QPixmap swatch(28, 16);
  swatch.fill(c);
  colour_button_->setIcon(QIcon(swatch));
  colour_button_->setText(c.name());
  updatePreview();
}

void MainWindow::setBrushWidth(int px) { width_box_->setValue(px); }
int MainWindow::brushWidth() const { return width_box_->value(); }
void MainWindow::setSmear(bool on) { smear_box_->setChecked(on); }

void MainWindow::chooseColour() { setColour(QColorDialog::getColor(colour_, this, tr("Paint colour"))); }

void MainWindow::onStroke(const QVector<QPointF>& points, const QVector<float>& pressure) {
  QElapsedTimer timer;
  timer.start();
  StrokeInput in;
  in.tool = tool_ == Tool::Smudge ? "smudge" : "paint";
  in.medium = medium().toStdString();
  in.color = runtime::Rgb8(static_cast<uchar>(colour_.red()), static_cast<uchar>(colour_.green()),
                           static_cast<uchar>(colour_.blue()));
  in.smear = smear_box_->isChecked();
  in.width = static_cast<float>(width_box_->value());
  for (const QPointF& p : points) in.points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  in.pressure.assign(pressure.begin(), pressure.end());
  QApplication::setOverrideCursor(Qt::WaitCursor);
  last_outcome_ = session_->paint(in);
  if (last_outcome_.ok) {
    refreshRect(last_outcome_.rect);
  }
  QApplication::restoreOverrideCursor();
  last_latency_ms_ = static_cast<double>(timer.nsecsElapsed()) / 1e6;
  updateControls();
  if (last_outcome_.ok) {
    const auto& ir = last_outcome_.report.interactions;
    QString extra;
    if (!ir.regions.empty())
      extra = tr(", %1 %2 region(s)").arg(ir.regions.size()).arg(in.tool == "smudge" ? tr("smudged") : tr("smeared"));
    say(tr("Stroke %1 (%2, %3): %4 ms%5")
            .arg(session_->strokeCount())
            .arg(q(in.medium), q(in.tool))
            .arg(static_cast<int>(std::lround(last_latency_ms_)))
            .arg(extra));
  } else {
    say(tr("Stroke not painted: %1").arg(q(last_outcome_.error)), true);
  }
  emit strokeFinished(last_outcome_.ok);
}

void MainWindow::undo() {
  if (!session_->undo()) return;
  refreshAll();
  updateControls();
  say(tr("Undone (%1 strokes)").arg(session_->strokeCount()));
}

void MainWindow::redo() {
  if (!session_->redo()) return;
  refreshAll();
  updateControls();
  say(tr("Redone (%1 strokes)").arg(session_->strokeCount()));
}

void MainWindow::dryCanvas() {
  session_->dry();
  updateControls();
  say(tr("The paint has dried: new strokes paint over it (Undo makes it wet again)"));
}

void MainWindow::clearCanvas() {
  session_->clear();
  refreshAll();
  updateControls();
  say(tr("Cleared (Undo brings it back)"));
}

bool MainWindow::newCanvas(cv::Size size, const Background& background) {
  try {
    auto s = std::make_unique<PaintSession>(size, background);
    s->setLibrary(session_->library(), session_->libraryFile());
    session_ = std::move(s);
  } catch (const std::exception& e) {
    showError(tr("New canvas"), q(e.what()));
    return false;
  }
  refreshAll();
  updateControls();
  return true;
}

// --- library loading -------------------------------------------------------------------

bool MainWindow::loading() const { return watcher_ && watcher_->isRunning(); }

void MainWindow::openLibrary(const QString& file) {
  if (loading()) {
    say(tr("Still loading a library; try again when it is done"), true);
    return;
  }
  if (!watcher_) {
    watcher_ = new QFutureWatcher<LoadedLibrary>(this);
    connect(watcher_, &QFutureWatcher<LoadedLibrary>::finished, this, &MainWindow::onLibraryLoaded);
  }
  progress_->setRange(0, 0);  // busy until the worker knows how many media there are
  progress_->setVisible(true);
  say(tr("Loading %1...").arg(file));
  const fs::path path = toPath(file);
  watcher_->setFuture(QtConcurrent::run([this, path] {
    return loadLibrary(path, [this](int done, int total, const std::string& m) {
      QMetaObject::invokeMethod(this, [this, done, total, m] { onProgress(done, total, q(m)); }, Qt::QueuedConnection);
    });
  }));
}

void MainWindow::onProgress(int done, int total, const QString& medium) {
  if (!loading()) return;
  progress_->setRange(0, std::max(total, 1));
  progress_->setValue(done);
  progress_->setFormat(medium.isEmpty() ? tr("%v/%m") : tr("%1 (%v/%m)").arg(medium));
  if (!medium.isEmpty()) say(tr("Loading medium %1 (%2 of %3)...").arg(medium).arg(done + 1).arg(total));
}

void MainWindow::onLibraryLoaded() {
  progress_->setVisible(false);
  LoadedLibrary lib = watcher_->result();
  if (!lib.ok()) {
    showError(tr("Cannot open library"), q(lib.error));
    emit libraryLoaded(false);
    return;
  }
  setLibrary(std::move(lib));
  emit libraryLoaded(true);
  if (!pending_session_.isEmpty()) {
    const QString s = pending_session_;
    pending_session_.clear();
    openSession(s);
  }
}

void MainWindow::setLibrary(LoadedLibrary lib) {
  const QString previous = medium();
  media_ = lib.media;
  session_->setLibrary(lib.index, lib.file);
  medium_box_->blockSignals(true);
  medium_box_->clear();
  auto* model = qobject_cast<QStandardItemModel*>(medium_box_->model());
  QStringList summary;
  int first_usable = -1;
  for (std::size_t i = 0; i < media_.size(); ++i) {
    const MediumInfo& m = media_[i];
    medium_box_->addItem(q(m.name));
    const int row = static_cast<int>(i);
    if (!m.usable) {
      if (model) model->item(row)->setEnabled(false);
      medium_box_->setItemData(row, q(m.error), Qt::ToolTipRole);
      summary << tr("%1 (unusable)").arg(q(m.name));
      continue;
    }
    if (first_usable < 0) first_usable = row;
    medium_box_->setItemData(row,
                             tr("%1 shape, %2 smear, %3 smudge exemplars; typical width %4 px")
                                 .arg(m.exemplars)
                                 .arg(m.smear_exemplars)
                                 .arg(m.smudge_exemplars)
                                 .arg(static_cast<int>(std::lround(m.typical_width))),
                             Qt::ToolTipRole);
    summary << q(m.name);
  }
  medium_box_->blockSignals(false);
  int keep = medium_box_->findText(previous);
  if (keep < 0 || !media_[static_cast<std::size_t>(keep)].usable) keep = first_usable;
  medium_box_->setCurrentIndex(-1);
  medium_box_->setCurrentIndex(keep);
  const QString name = QFileInfo(q(lib.file.string())).fileName();
  library_label_->setText(tr("%1: %2").arg(name, summary.join(", ")));
  library_label_->setToolTip(q(lib.file.string()));
  setWindowTitle(tr("RealBrush - %1").arg(name));
  updateControls();
  say(tr("Loaded %1 (%2 media) in %3 s").arg(name).arg(media_.size()).arg(lib.milliseconds / 1000.0, 0, 'f', 1));
}

// --- files ------------------------------------------------------------------------------

bool MainWindow::savePng(const QString& file) {
  try {
    session_->savePng(toPath(file));
  } catch (const std::exception& e) {
    showError(tr("Export PNG"), q(e.what()));
    return false;
  }
  say(tr("Wrote %1").arg(QFileInfo(file).fileName()));
  return true;
}

bool MainWindow::saveSession(const QString& file) {
  try {
    session_->saveScript(toPath(file));
  } catch (const std::exception& e) {
    showError(tr("Save session"), q(e.what()));
    return false;
  }
  say(tr("Saved %1 (%2 strokes)").arg(QFileInfo(file).fileName()).arg(session_->strokeCount()));
  return true;
}

bool MainWindow::openSession(const QString& file) {
  if (!session_->hasLibrary()) {
    showError(tr("Open session"), tr("%1: open a library first (File > Open library)").arg(file));
    return false;
  }
  // Painting a whole script blocks, as rb-paint does: ~10-20 ms a stroke.
  QApplication::setOverrideCursor(Qt::WaitCursor);
  std::unique_ptr<PaintSession> s;
  QString error;
  try {
    // Painted with the open library, whatever the script's "library" names.
    s = PaintSession::fromScript(toPath(file), session_->library(), session_->libraryFile());
  } catch (const std::exception& e) {
    error = q(e.what());
  }
  QApplication::restoreOverrideCursor();
  if (!s) {
    showError(tr("Open session"), error);
    return false;
  }
  session_ = std::move(s);
  refreshAll();
  updateControls();
  say(tr("Opened %1 (%2 strokes)").arg(file).arg(session_->strokeCount()));
  return true;
}

void MainWindow::openLibraryDialog() {
  const QString f = QFileDialog::getOpenFileName(this, tr("Open media library"), QString(),
                                                 tr("Media libraries (*.rblib);;All files (*)"));
  if (!f.isEmpty()) openLibrary(f);
}

void MainWindow::openSessionDialog() {
  const QString f = QFileDialog::getOpenFileName(this, tr("Open session (rb-paint script)"), QString(),
                                                 tr("Stroke scripts (*.json);;All files (*)"));
  if (!f.isEmpty()) openSession(f);
}

void MainWindow::saveSessionDialog() {
  QString f = QFileDialog::getSaveFileName(this, tr("Save session as rb-paint script"), tr("painting.json"),
                                           tr("Stroke scripts (*.json)"));
  if (f.isEmpty()) return;
  if (QFileInfo(f).suffix().isEmpty()) f += ".json";
  saveSession(f);
}

void MainWindow::savePngDialog() {
  QString f = QFileDialog::getSaveFileName(this, tr("Export picture"), tr("painting.png"), tr("PNG images (*.png)"));
  if (f.isEmpty()) return;
  if (QFileInfo(f).suffix().compare("png", Qt::CaseInsensitive) != 0) f += ".png";
  savePng(f);
}

}  // namespace realbrush::app
