#include "realbrush/app/main_window.hpp"

#include <algorithm>
#include <cmath>

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QCheckBox>
#include <QCloseEvent>
#include <QDialog>
#include <QDialogButtonBox>
#include <QDockWidget>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QImageReader>
#include <QLineEdit>
#include <QDoubleSpinBox>
#include <QListWidget>
#include <QSettings>
#include <QTimer>
#include <QToolButton>
#include <QHash>
#include <QLocale>
#include <QPainter>
#include <QVBoxLayout>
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
#include "realbrush/db/library.hpp"
#include "realbrush/runtime/exemplar_data.hpp"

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
  {
    // Habits: the colour, width and pressure curve of the last run (the medium once a
    // library is in, the library in main()).
    QSettings settings;
    const QColor c(settings.value("colour").toString());
    if (c.isValid()) colour_ = c;
    for (const QVariant& v : settings.value("recentColours").toList()) {
      const QColor rc(v.toString());
      if (rc.isValid() && recent_colours_.size() < kRecentColours) recent_colours_.push_back(rc);
    }
  }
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

QString MainWindow::lastLibrary() {
  const QString f = QSettings().value("library").toString();
  return !f.isEmpty() && QFileInfo::exists(f) ? f : QString();
}

void MainWindow::buildUi() {
  setWindowTitle(tr("RealBrush"));
  view_ = new CanvasView;
  view_->setObjectName("canvas");
  scroll_ = new QScrollArea;
  scroll_->setWidget(view_);
  scroll_->setAlignment(Qt::AlignCenter);
  scroll_->setBackgroundRole(QPalette::Dark);
  setCentralWidget(scroll_);
  connect(view_, &CanvasView::strokeDrawn, this, &MainWindow::onStroke);
  connect(view_, &CanvasView::colourPicked, this, &MainWindow::pickColourAt);
  connect(view_, &CanvasView::clicked, this, &MainWindow::pickStrokeAt);
  connect(view_, &CanvasView::strokeRefused, this, [this] {
    if (loading())
      say(tr("Nothing painted: the library is still loading (%1); painting starts when it is in")
              .arg(progress_->format().replace("%v", QString::number(progress_->value())).replace("%m", QString::number(progress_->maximum()))),
          true);
    else
      say(tr("Nothing painted: open a media library first (File > Open library, Ctrl+L)"), true);
  });
  connect(view_, &CanvasView::zoomChanged, this, &MainWindow::showZoom);

  // Actions.
  auto* open_lib = new QAction(tr("Open &library..."), this);
  open_lib->setShortcut(QKeySequence(tr("Ctrl+L")));
  connect(open_lib, &QAction::triggered, this, &MainWindow::openLibraryPrompted);
  auto* open_session = new QAction(tr("&Open session..."), this);
  open_session->setShortcut(QKeySequence::Open);
  connect(open_session, &QAction::triggered, this, &MainWindow::openSessionDialog);
  auto* save_session = new QAction(tr("&Save session..."), this);
  save_session->setShortcut(QKeySequence::Save);
  connect(save_session, &QAction::triggered, this, &MainWindow::saveSessionDialog);
  auto* save_png = new QAction(tr("&Export..."), this);
  save_png->setShortcut(QKeySequence(tr("Ctrl+E")));
  save_png->setToolTip(tr("PNG 8 or 16 bit (the flattened picture) or OpenRaster .ora (every layer; MyPaint, Krita, GIMP)"));
  connect(save_png, &QAction::triggered, this, &MainWindow::exportDialog);
  auto* new_canvas = new QAction(tr("&New canvas..."), this);
  new_canvas->setShortcut(QKeySequence::New);
  connect(new_canvas, &QAction::triggered, this, [this] { showNewCanvasDialog(); });
  auto* quit = new QAction(tr("&Quit"), this);
  quit->setShortcut(QKeySequence(tr("Ctrl+Q")));  // QKeySequence::Quit is empty on some platforms
  connect(quit, &QAction::triggered, this, &QWidget::close);

  undo_action_ = new QAction(tr("&Undo"), this);
  undo_action_->setShortcut(QKeySequence::Undo);
  connect(undo_action_, &QAction::triggered, this, &MainWindow::undo);
  redo_action_ = new QAction(tr("&Redo"), this);
  // Ctrl+Shift+Z and Ctrl+Y both, whatever the platform's own redo key is.
  redo_action_->setShortcuts({QKeySequence(tr("Ctrl+Shift+Z")), QKeySequence(tr("Ctrl+Y"))});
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
  pick_action_ = new QAction(tr("P&ick stroke"), tools);
  pick_action_->setCheckable(true);
  pick_action_->setShortcut(QKeySequence(tr("K")));
  pick_action_->setToolTip(tr("Click a painted stroke to select it: Reroll, Repaint, and the exemplar pieces that made it (K)"));
  connect(paint_action_, &QAction::triggered, this, [this] { selectTool(Tool::Paint); });
  connect(smudge_action_, &QAction::triggered, this, [this] { selectTool(Tool::Smudge); });
  connect(pick_action_, &QAction::triggered, this, [this] { selectTool(Tool::Pick); });
  reroll_action_ = new QAction(tr("&Reroll stroke"), this);
  reroll_action_->setShortcut(QKeySequence(tr("Ctrl+R")));
  reroll_action_->setToolTip(tr("Synthesize the selected stroke again with another seed; the strokes over it are repainted (Ctrl+R)"));
  connect(reroll_action_, &QAction::triggered, this, &MainWindow::rerollSelected);
  repaint_action_ = new QAction(tr("Repaint &stroke in the chosen medium"), this);
  connect(repaint_action_, &QAction::triggered, this, [this] { repaintInMedium(medium(), false); });
  repaint_all_action_ = new QAction(tr("Repaint &all in the chosen medium"), this);
  repaint_all_action_->setToolTip(tr("Every paint stroke again with the medium chosen in the tool bar: the same paths, colours and order"));
  connect(repaint_all_action_, &QAction::triggered, this, [this] { repaintInMedium(medium(), true); });
  auto* narrower = new QAction(tr("Narrower brush"), this);
  narrower->setShortcut(QKeySequence(Qt::Key_BracketLeft));
  connect(narrower, &QAction::triggered, this, [this] { changeWidth(1 / 1.15); });
  auto* wider = new QAction(tr("Wider brush"), this);
  wider->setShortcut(QKeySequence(Qt::Key_BracketRight));
  connect(wider, &QAction::triggered, this, [this] { changeWidth(1.15); });

  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(new_canvas);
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
  edit->addSeparator();
  edit->addAction(reroll_action_);
  edit->addAction(repaint_action_);
  edit->addAction(repaint_all_action_);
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
  tool_menu->addAction(pick_action_);
  tool_menu->addSeparator();
  tool_menu->addAction(narrower);
  tool_menu->addAction(wider);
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
  bar->addAction(pick_action_);
  bar->addSeparator();
  bar->addWidget(new QLabel(tr(" Medium ")));
  medium_box_ = new QComboBox;
  medium_box_->setMinimumContentsLength(10);
  medium_box_->setToolTip(tr("The library's media; greyed out ones have no usable exemplars"));
  bar->addWidget(medium_box_);
  connect(medium_box_, &QComboBox::currentIndexChanged, this, [this](int i) {
    if (i < 0) return;
    const std::string name = medium_box_->itemText(i).toStdString();
    // The medium's typical width until the user has chosen a width: then theirs stays.
    for (const MediumInfo& m : media_) {
      if (m.name == name && m.usable && m.typical_width > 0 && !width_chosen_) {
        applying_medium_width_ = true;
        width_box_->setValue(static_cast<int>(std::lround(m.typical_width)));
        applying_medium_width_ = false;
      }
    }
    if (session_->hasLibrary()) QSettings().setValue("medium", medium_box_->itemText(i));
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
  {
    const QSettings settings;
    width_chosen_ = settings.contains("width");
    width_box_->setValue(settings.value("width", 30).toInt());
  }
  width_box_->setSuffix(tr(" px"));
  width_box_->setToolTip(tr("Base width; a tablet's pressure scales it by 0.2 + 0.8 pressure. [ and ] change it"));
  connect(width_box_, &QSpinBox::valueChanged, this, [this](int v) {
    if (!applying_medium_width_) {
      width_chosen_ = true;
      QSettings().setValue("width", v);
    }
    updatePreview();
  });
  bar->addWidget(width_box_);
  bar->addWidget(new QLabel(tr("  Pressure curve ")));
  pressure_box_ = new QDoubleSpinBox;
  pressure_box_->setObjectName("pressureCurve");
  pressure_box_->setRange(0.25, 4.0);
  pressure_box_->setSingleStep(0.25);
  pressure_box_->setDecimals(2);
  pressure_box_->setValue(QSettings().value("pressureCurve", 1.0).toDouble());
  pressure_box_->setToolTip(tr("A tablet's pressure p is used as p^curve: 1 linear, above 1 a light touch paints thinner, below 1 thicker"));
  connect(pressure_box_, &QDoubleSpinBox::valueChanged, this, [](double v) { QSettings().setValue("pressureCurve", v); });
  bar->addWidget(pressure_box_);
  bar->addWidget(new QLabel(tr("  ")));
  bar->addWidget(new QLabel(tr("  Colour model ")));
  colour_model_box_ = new QComboBox;
  colour_model_box_->setObjectName("colourModel");
  colour_model_box_->addItem(tr("L"), QString());
  colour_model_box_->addItem(tr("full"), QStringLiteral("full"));
  colour_model_box_->addItem(tr("paper"), QStringLiteral("paper"));
  colour_model_box_->setToolTip(tr("L: your colour, texture from the exemplars' lightness; full: also the exemplars' own "
                                   "chroma (sparkles, hue shifts); paper: every colour as dark as the photographed ink. "
                                   "Saved with each stroke"));
  colour_model_box_->setCurrentIndex(std::max(0, colour_model_box_->findData(QSettings().value("colourModel").toString())));
  connect(colour_model_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { QSettings().setValue("colourModel", colour_model_box_->currentData().toString()); });
  bar->addWidget(colour_model_box_);
  smear_box_ = new QCheckBox(tr("Smear"));
  smear_box_->setChecked(true);
  smear_box_->setToolTip(tr("Paint drags the wet paint it crosses along (media with smear exemplars)"));
  bar->addWidget(smear_box_);
  bar->addSeparator();
  bar->addAction(undo_action_);
  bar->addAction(redo_action_);
  bar->addAction(dry_action_);
  bar->addAction(clear_action_);

  // Recent colours: a click paints with one again.
  addToolBarBreak();  // its own row: in the brush bar's row it would overflow on a small window
  QToolBar* recent = addToolBar(tr("Recent colours"));
  recent->setObjectName("recentColours");
  recent->setMovable(false);
  recent->addWidget(new QLabel(tr(" Recent ")));
  for (int i = 0; i < kRecentColours; ++i) {
    auto* b = new QToolButton;
    b->setObjectName(QStringLiteral("recentColour%1").arg(i));
    b->setAutoRaise(true);
    connect(b, &QToolButton::clicked, this, [this, i] {
      if (i < recent_colours_.size()) setColour(recent_colours_[i]);
    });
    recent_actions_.push_back(recent->addWidget(b));  // a tool bar shows its widgets through these
    recent_buttons_.push_back(b);
  }
  updateRecentColours();
  buildStrokePanel();
  buildLayersPanel();

  autosave_timer_ = new QTimer(this);
  autosave_timer_->setSingleShot(true);
  connect(autosave_timer_, &QTimer::timeout, this, [this] { autosaveNow(); });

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
  view_->setImage(toImage(session_->flattened()));
  updateLayersPanel();
}

void MainWindow::refreshRect(const cv::Rect& r0) {
  const cv::Rect r = r0 & cv::Rect(0, 0, session_->size().width, session_->size().height);
  if (r.empty()) return;
  // The layers flattened over the stroke's rectangle only (the same pixels as flattened()).
  const cv::Mat bgr8 = session_->flattened(r);
  QImage& img = view_->image();
  for (int y = 0; y < r.height; ++y) std::copy_n(bgr8.ptr<uchar>(y), 3 * r.width, img.scanLine(r.y + y) + 3 * r.x);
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
  const bool picked = selected_ >= 0 && static_cast<std::size_t>(selected_) < session_->strokeCount();
  reroll_action_->setEnabled(have && picked);
  repaint_action_->setEnabled(have && picked);
  repaint_all_action_->setEnabled(have && session_->paintedStrokeCount() > 0);
  view_->setPickMode(tool_ == Tool::Pick);
  const QString file = session_file_.isEmpty() ? tr("untitled") : QFileInfo(session_file_).fileName();
  const QString lib = session_->hasLibrary() ? QFileInfo(q(session_->libraryFile().string())).fileName() : QString();
  setWindowTitle(tr("RealBrush - %1%2").arg(lib.isEmpty() ? tr("no library") : lib,
                                           session_->modified() ? tr(" - %1 *").arg(file) : tr(" - %1").arg(file)));
  updatePreview();
}

void MainWindow::noteChange() {
  // At most the interval after a change, however many follow it.
  if (autosave_ && session_->revision() != autosaved_rev_ && !autosave_timer_->isActive()) autosave_timer_->start();
  if (selected_ >= 0 && static_cast<std::size_t>(selected_) >= session_->strokeCount()) selectStroke(-1);
  else if (selected_ >= 0) showStrokePanel();
  updateControls();
}

void MainWindow::updatePreview() {
  view_->setPreview(tool_ == Tool::Paint ? colour_ : QColor(90, 90, 90), width_box_->value());
}

void MainWindow::selectTool(Tool tool) {
  tool_ = tool;
  paint_action_->setChecked(tool == Tool::Paint);
  smudge_action_->setChecked(tool == Tool::Smudge);
  pick_action_->setChecked(tool == Tool::Pick);
  updateControls();
  say(tool == Tool::Paint    ? tr("Paint")
      : tool == Tool::Smudge ? tr("Smudge: drag a finger through the paint")
                             : tr("Pick: click a stroke to select it (Ctrl+R rerolls it)"));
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
  QSettings().setValue("colour", c.name());
  updatePreview();
}

void MainWindow::rememberColour(const QColor& c) {
  recent_colours_.removeAll(c);
  recent_colours_.push_front(c);
  while (recent_colours_.size() > kRecentColours) recent_colours_.pop_back();
  QVariantList list;
  for (const QColor& rc : recent_colours_) list.push_back(rc.name());
  QSettings().setValue("recentColours", list);
  updateRecentColours();
}

void MainWindow::updateRecentColours() {
  for (int i = 0; i < recent_buttons_.size(); ++i) {
    QToolButton* b = recent_buttons_[i];
    const bool have = i < recent_colours_.size();
    if (i < recent_actions_.size()) recent_actions_[i]->setVisible(have);
    if (!have) continue;
    QPixmap swatch(16, 16);
    swatch.fill(recent_colours_[i]);
    b->setIcon(QIcon(swatch));
    b->setToolTip(recent_colours_[i].name());
  }
}

void MainWindow::changeWidth(double factor) {
  const int w = width_box_->value();
  int next = static_cast<int>(std::lround(w * factor));
  if (next == w) next += factor > 1 ? 1 : -1;  // always a step, even at 2-7 px
  width_box_->setValue(next);
  say(tr("Width %1 px").arg(width_box_->value()));
}

void MainWindow::setPressureCurve(double gamma) { pressure_box_->setValue(gamma); }
double MainWindow::pressureCurve() const { return pressure_box_->value(); }

void MainWindow::pickColourAt(const QPointF& p) {
  const cv::Point at(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  const QImage& img = view_->image();
  if (!img.rect().contains(at.x, at.y)) return;
  const uchar* px = img.constScanLine(at.y) + 3 * at.x;  // BGR888
  setColour(QColor(px[2], px[1], px[0]));
  say(tr("Colour %1 picked from the canvas").arg(colour_.name()));
}

void MainWindow::setBrushWidth(int px) { width_box_->setValue(px); }
int MainWindow::brushWidth() const { return width_box_->value(); }
void MainWindow::setSmear(bool on) { smear_box_->setChecked(on); }

void MainWindow::chooseColour() { setColour(QColorDialog::getColor(colour_, this, tr("Paint colour"))); }

void MainWindow::onStroke(const QVector<QPointF>& points, const QVector<float>& pressure, const QVector<QPointF>& tilt) {
  QElapsedTimer timer;
  timer.start();
  StrokeInput in;
  in.tool = tool_ == Tool::Smudge ? "smudge" : "paint";
  in.medium = medium().toStdString();
  in.color = runtime::Rgb8(static_cast<uchar>(colour_.red()), static_cast<uchar>(colour_.green()),
                           static_cast<uchar>(colour_.blue()));
  in.smear = smear_box_->isChecked();
  if (in.tool == "paint") in.colour_model = colour_model_box_->currentData().toString().toStdString();
  in.width = static_cast<float>(width_box_->value());
  for (const QPointF& p : points) in.points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  const double gamma = pressure_box_->value();
  for (float p : pressure) in.pressure.push_back(static_cast<float>(std::pow(std::clamp(static_cast<double>(p), 0.0, 1.0), gamma)));
  for (const QPointF& t : tilt) in.tilt.emplace_back(static_cast<float>(t.x()), static_cast<float>(t.y()));
  QApplication::setOverrideCursor(Qt::WaitCursor);
  last_outcome_ = session_->paint(in);
  if (last_outcome_.ok) {
    refreshRect(last_outcome_.rect);
  }
  QApplication::restoreOverrideCursor();
  last_latency_ms_ = static_cast<double>(timer.nsecsElapsed()) / 1e6;
  if (last_outcome_.ok) {
    if (in.tool == "paint") rememberColour(colour_);
    noteChange();
  }
  updateControls();
  if (last_outcome_.ok) {
    const auto& ir = last_outcome_.report.interactions;
    QString extra;
    if (!ir.regions.empty())
      extra = tr(", %1 %2 region(s)").arg(ir.regions.size()).arg(in.tool == "smudge" ? tr("smudged") : tr("smeared"));
    say(tr("Stroke %1 (%2, %3): %4 ms%5")
            .arg(session_->paintedStrokeCount())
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
  noteChange();
  say(tr("Undone (%1 strokes)").arg(session_->paintedStrokeCount()));
}

void MainWindow::redo() {
  if (!session_->redo()) return;
  refreshAll();
  noteChange();
  say(tr("Redone (%1 strokes)").arg(session_->paintedStrokeCount()));
}

void MainWindow::dryCanvas() {
  if (!session_->dry()) {
    say(tr("Nothing to dry: no paint is wet"));
    return;
  }
  noteChange();
  say(tr("The paint has dried: new strokes paint over it (Undo makes it wet again)"));
}

void MainWindow::clearCanvas() {
  session_->clear();
  refreshAll();
  noteChange();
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
  session_file_.clear();
  selected_ = -1;
  refreshAll();
  noteChange();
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
  const QString remembered = QSettings().value("medium").toString();
  int keep = medium_box_->findText(previous.isEmpty() ? remembered : previous);
  if (keep < 0 || !media_[static_cast<std::size_t>(keep)].usable) keep = first_usable;
  medium_box_->setCurrentIndex(-1);
  medium_box_->setCurrentIndex(keep);
  const QString name = QFileInfo(q(lib.file.string())).fileName();
  if (QFileInfo(q(lib.file.string())).isFile()) QSettings().setValue("library", QFileInfo(q(lib.file.string())).absoluteFilePath());
  library_label_->setText(tr("%1: %2").arg(name, summary.join(", ")));
  library_label_->setToolTip(q(lib.file.string()));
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
  session_->markSaved();
  session_file_ = file;
  updateControls();
  say(tr("Saved %1 (%2 strokes)").arg(QFileInfo(file).fileName()).arg(session_->paintedStrokeCount()));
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
  selected_ = -1;
  if (!pending_recovery_dir_.isEmpty() && QFileInfo(file).absolutePath() == QFileInfo(pending_recovery_dir_ + "/x").absolutePath()) {
    // A recovered session is in no file of the user's: unsaved until they save it, and
    // autosaved again into this window's own folder before the dead one goes.
    session_->markUnsaved();
    session_file_.clear();
    autosaveNow();
    Autosave::discard(pending_recovery_dir_);
    pending_recovery_dir_.clear();
    refreshAll();
    noteChange();
    say(tr("Recovered %1 strokes from the autosave").arg(session_->paintedStrokeCount()));
    return true;
  }
  session_file_ = file;
  refreshAll();
  noteChange();
  say(tr("Opened %1 (%2 strokes)").arg(file).arg(session_->paintedStrokeCount()));
  return true;
}

void MainWindow::openLibraryDialog() {
  const QString f = QFileDialog::getOpenFileName(this, tr("Open media library"), QString(),
                                                 tr("Media libraries (*.rblib);;All files (*)"));
  if (!f.isEmpty()) openLibrary(f);
}

void MainWindow::openLibraryPrompted() { openLibraryDialog(); }

void MainWindow::openSessionDialog() {
  if (!maybeKeepWork(tr("opening another session"))) return;
  const QString f = QFileDialog::getOpenFileName(this, tr("Open session (rb-paint script)"), QString(),
                                                 tr("Stroke scripts (*.json);;All files (*)"));
  if (!f.isEmpty()) openSession(f);
}

void MainWindow::saveSessionDialog() { saveSessionPrompted(); }

bool MainWindow::saveSessionPrompted() {
  QString f = QFileDialog::getSaveFileName(this, tr("Save session as rb-paint script"),
                                           session_file_.isEmpty() ? tr("painting.json") : session_file_,
                                           tr("Stroke scripts (*.json)"));
  if (f.isEmpty()) return false;
  if (QFileInfo(f).suffix().isEmpty()) f += ".json";
  return saveSession(f);
}

bool MainWindow::exportPicture(const QString& file, int bits) {
  const bool ora = QFileInfo(file).suffix().compare("ora", Qt::CaseInsensitive) == 0;
  try {
    if (ora) session_->saveOra(toPath(file));
    else session_->savePng(toPath(file), bits);
  } catch (const std::exception& e) {
    showError(tr("Export"), q(e.what()));
    return false;
  }
  say(ora ? tr("Wrote %1 (%2 layers)").arg(QFileInfo(file).fileName()).arg(session_->layerCount())
          : tr("Wrote %1 (%2-bit)").arg(QFileInfo(file).fileName()).arg(bits));
  return true;
}

void MainWindow::exportDialog() {
  const QString png8 = tr("PNG, 8 bits a channel (*.png)"), png16 = tr("PNG, 16 bits a channel (*.png)"),
                ora = tr("OpenRaster, every layer (*.ora)");
  QString chosen;
  QString f = QFileDialog::getSaveFileName(this, tr("Export picture"), tr("painting.png"),
                                           png8 + ";;" + png16 + ";;" + ora, &chosen);
  if (f.isEmpty()) return;
  const QString want = chosen == ora ? "ora" : "png";
  const QString suffix = QFileInfo(f).suffix().toLower();
  if (suffix != "png" && suffix != "ora") f += "." + want;
  exportPicture(f, chosen == png16 ? 16 : 8);
}

void MainWindow::savePngDialog() {
  QString f = QFileDialog::getSaveFileName(this, tr("Export picture"), tr("painting.png"), tr("PNG images (*.png)"));
  if (f.isEmpty()) return;
  if (QFileInfo(f).suffix().compare("png", Qt::CaseInsensitive) != 0) f += ".png";
  savePng(f);
}

// --- nothing lost -------------------------------------------------------------------------

void MainWindow::closeEvent(QCloseEvent* e) {
  if (!maybeKeepWork(tr("quitting"))) {
    e->ignore();
    return;
  }
  // A clean exit: this window's autosave goes (the work is saved, or the user let it go).
  autosave_timer_->stop();
  autosave_.reset();
  e->accept();
}

bool MainWindow::maybeKeepWork(const QString& doing) {
  if (!session_->modified() || session_->paintedStrokeCount() == 0 && session_file_.isEmpty()) return true;
  QMessageBox box(QMessageBox::Warning, tr("Unsaved painting"),
                  tr("The painting has changes that are not saved (%1 strokes). Save them before %2?")
                      .arg(session_->paintedStrokeCount())
                      .arg(doing),
                  QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, this);
  box.setObjectName("unsavedBox");
  box.setDefaultButton(QMessageBox::Save);
  switch (box.exec()) {
    case QMessageBox::Save:
      return session_file_.isEmpty() ? saveSessionPrompted() : saveSession(session_file_);
    case QMessageBox::Discard:
      return true;
    default:
      return false;
  }
}

bool MainWindow::enableAutosave(const QString& root, int interval_ms) {
  try {
    autosave_ = std::make_unique<Autosave>(root);
  } catch (const std::exception& e) {
    showError(tr("Autosave"), tr("%1: the painting will not be autosaved").arg(q(e.what())));
    return false;
  }
  autosave_timer_->setInterval(std::clamp(interval_ms, 1, 30000));
  autosaved_rev_ = 0;
  noteChange();
  return true;
}

bool MainWindow::autosaveNow() {
  if (!autosave_ || session_->revision() == autosaved_rev_) return false;
  if (session_->strokeCount() == 0 && autosave_->writes() == 0) {
    autosaved_rev_ = session_->revision();  // an empty canvas: nothing to recover
    return false;
  }
  const int n = static_cast<int>(session_->paintedStrokeCount());
  emit autosaveStarting(n);
  try {
    autosave_->write(*session_);
  } catch (const std::exception& e) {
    say(tr("Autosave failed: %1").arg(q(e.what())), true);
    autosave_timer_->start();  // try again later; the last good autosave stays
    return false;
  }
  autosaved_rev_ = session_->revision();
  emit autosaved(n);
  return true;
}

bool MainWindow::offerRecovery(const QString& root) {
  const std::vector<CrashedSession> crashed = Autosave::findCrashed(root);
  if (crashed.empty()) return false;
  const CrashedSession& c = crashed.front();
  QMessageBox box(QMessageBox::Question, tr("Recover painting"),
                  tr("rb-paint-app did not close properly. Recover the painting autosaved at %1 (%2 strokes)?")
                      .arg(QLocale().toString(c.saved_at.toLocalTime(), QLocale::ShortFormat))
                      .arg(c.strokes),
                  QMessageBox::NoButton, this);
  box.setObjectName("recoverBox");
  QPushButton* recover = box.addButton(tr("&Recover"), QMessageBox::AcceptRole);
  recover->setObjectName("recover");
  QPushButton* discard = box.addButton(tr("&Discard"), QMessageBox::DestructiveRole);
  discard->setObjectName("discard");
  QPushButton* later = box.addButton(tr("&Not now"), QMessageBox::RejectRole);
  later->setObjectName("later");
  box.setDefaultButton(recover);
  box.exec();
  if (box.clickedButton() == discard) {
    Autosave::discard(c.dir);
    return false;
  }
  if (box.clickedButton() != recover) return false;
  // The autosaved canvas at once; the strokes are painted again once a library is in.
  const QImage shown(c.png);
  if (!shown.isNull() && !session_->hasLibrary()) view_->setImage(shown);
  pending_recovery_dir_ = c.dir;
  recovery_library_ = c.library;
  if (session_->hasLibrary() && !loading()) return openSession(c.script);
  pending_session_ = c.script;
  say(tr("Recovering %1 strokes once the library has loaded").arg(c.strokes));
  return true;
}

// --- picking a stroke ---------------------------------------------------------------------

// --- document: new canvas, layers ------------------------------------------------------------

void MainWindow::setColourModel(const QString& model) {
  colour_model_box_->setCurrentIndex(std::max(0, colour_model_box_->findData(model == "L" ? QString() : model)));
}

QString MainWindow::colourModel() const { return colour_model_box_->currentData().toString(); }

QDialog* MainWindow::showNewCanvasDialog() {
  auto* dlg = new QDialog(this);
  dlg->setObjectName("newCanvasDialog");
  dlg->setWindowTitle(tr("New canvas"));
  dlg->setAttribute(Qt::WA_DeleteOnClose);
  auto* form = new QFormLayout(dlg);
  auto* w = new QSpinBox;
  w->setObjectName("canvasWidth");
  auto* h = new QSpinBox;
  h->setObjectName("canvasHeight");
  for (QSpinBox* b : {w, h}) {
    b->setRange(1, runtime::TiledCanvas::kMaxSide);
    b->setSuffix(tr(" px"));
  }
  w->setValue(session_->size().width);
  h->setValue(session_->size().height);
  auto* size_row = new QHBoxLayout;
  size_row->addWidget(w);
  size_row->addWidget(new QLabel(QStringLiteral("x")));
  size_row->addWidget(h);
  form->addRow(tr("Size"), size_row);
  auto* paper = new QPushButton;
  paper->setObjectName("paperColour");
  auto paper_colour = std::make_shared<QColor>(session_->background().paper[0], session_->background().paper[1],
                                               session_->background().paper[2]);
  auto showPaper = [paper, paper_colour] {
    paper->setText(paper_colour->name());
    QPixmap px(16, 16);
    px.fill(*paper_colour);
    paper->setIcon(QIcon(px));
  };
  showPaper();
  connect(paper, &QPushButton::clicked, dlg, [dlg, paper_colour, showPaper] {
    const QColor c = QColorDialog::getColor(*paper_colour, dlg, tr("Paper colour"));
    if (c.isValid()) *paper_colour = c;
    showPaper();
  });
  form->addRow(tr("Paper colour"), paper);
  auto* photo = new QLineEdit;
  photo->setObjectName("photo");
  photo->setPlaceholderText(tr("none: plain paper"));
  auto* browse = new QPushButton(tr("Browse..."));
  auto* photo_row = new QHBoxLayout;
  photo_row->addWidget(photo, 1);
  photo_row->addWidget(browse);
  form->addRow(tr("Photo to paint over"), photo_row);
  // A chosen photo gives the canvas its size (the user may change it after).
  connect(photo, &QLineEdit::textChanged, dlg, [photo, w, h] {
    if (!QFileInfo(photo->text()).isFile()) return;
    const QSize sz = QImageReader(photo->text()).size();
    if (sz.isValid()) {
      w->setValue(std::min(sz.width(), runtime::TiledCanvas::kMaxSide));
      h->setValue(std::min(sz.height(), runtime::TiledCanvas::kMaxSide));
    }
  });
  connect(browse, &QPushButton::clicked, dlg, [dlg, photo] {
    const QString f = QFileDialog::getOpenFileName(dlg, tr("Photo to paint over"), QString(),
                                                   tr("Images (*.png *.jpg *.jpeg *.tif *.tiff)"));
    if (f.isEmpty()) return;
    photo->setText(f);
  });
  auto* layer = new QCheckBox(tr("Start with a paint layer"));
  layer->setObjectName("paintLayer");
  layer->setChecked(true);
  layer->setToolTip(tr("Paint on a layer of its own above the paper or photo (a photo then does not smear)"));
  form->addRow(QString(), layer);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  form->addRow(buttons);
  connect(buttons, &QDialogButtonBox::rejected, dlg, &QDialog::reject);
  connect(buttons, &QDialogButtonBox::accepted, dlg, [this, dlg, w, h, paper_colour, photo, layer] {
    if (!maybeKeepWork(tr("starting a new canvas"))) return;
    Background bg;
    bg.paper = runtime::Rgb8(static_cast<uchar>(paper_colour->red()), static_cast<uchar>(paper_colour->green()),
                             static_cast<uchar>(paper_colour->blue()));
    bg.photo = toPath(photo->text().trimmed());
    if (!newCanvas(cv::Size(w->value(), h->value()), bg)) return;  // the error is shown; the dialog stays
    if (layer->isChecked()) {
      session_->addLayer();
      session_->markSaved();  // an empty canvas with a layer is nothing to lose
      refreshAll();
      updateControls();
    }
    say(tr("New %1 x %2 canvas").arg(w->value()).arg(h->value()));
    dlg->accept();
  });
  dlg->setModal(false);  // tests fill it in; a user may look at the canvas meanwhile
  dlg->show();
  return dlg;
}

void MainWindow::buildLayersPanel() {
  layers_dock_ = new QDockWidget(tr("Layers"), this);
  layers_dock_->setObjectName("layersPanel");
  auto* box = new QWidget;
  auto* layout = new QVBoxLayout(box);
  layers_list_ = new QListWidget;
  layers_list_->setObjectName("layers");
  layers_list_->setToolTip(tr("Top layer first. The checkbox shows or hides a layer; the selected one is painted on; "
                              "double click to rename. A stroke smears and smudges its own layer's paint only"));
  layout->addWidget(layers_list_, 1);
  auto* opacity_row = new QHBoxLayout;
  opacity_row->addWidget(new QLabel(tr("Opacity")));
  layer_opacity_ = new QSpinBox;
  layer_opacity_->setObjectName("layerOpacity");
  layer_opacity_->setRange(0, 100);
  layer_opacity_->setSuffix(tr(" %"));
  opacity_row->addWidget(layer_opacity_, 1);
  layout->addLayout(opacity_row);
  auto* buttons = new QHBoxLayout;
  auto button = [&](const char* name, const QString& text, const QString& tip) {
    auto* b = new QToolButton;
    b->setObjectName(name);
    b->setText(text);
    b->setToolTip(tip);
    buttons->addWidget(b);
    return b;
  };
  QToolButton* add = button("addLayer", tr("Add"), tr("A new paint layer above the current one"));
  delete_layer_ = button("deleteLayer", tr("Delete"), tr("Delete the current paint layer and its strokes (undoable)"));
  layer_up_ = button("layerUp", tr("Up"), tr("Move the current paint layer up"));
  layer_down_ = button("layerDown", tr("Down"), tr("Move the current paint layer down"));
  layout->addLayout(buttons);
  connect(add, &QToolButton::clicked, this, &MainWindow::addLayer);
  connect(delete_layer_, &QToolButton::clicked, this, &MainWindow::deleteLayer);
  connect(layer_up_, &QToolButton::clicked, this, [this] { moveLayer(+1); });
  connect(layer_down_, &QToolButton::clicked, this, [this] { moveLayer(-1); });
  connect(layer_opacity_, &QSpinBox::valueChanged, this, &MainWindow::setLayerOpacity);
  connect(layers_list_, &QListWidget::currentRowChanged, this, [this](int row) {
    if (updating_layers_ || row < 0) return;
    session_->setCurrentLayer(static_cast<int>(session_->layerCount()) - 1 - row);
    updateLayersPanel();
    say(tr("Painting on %1").arg(q(session_->layer(session_->currentLayer()).name)));
  });
  connect(layers_list_, &QListWidget::itemChanged, this, [this](QListWidgetItem* item) {
    if (updating_layers_) return;
    const int i = static_cast<int>(session_->layerCount()) - 1 - layers_list_->row(item);
    const bool vis = item->checkState() == Qt::Checked;
    if (session_->setLayerVisible(i, vis)) layersEdited(vis ? tr("Shown") : tr("Hidden"));
    else if (session_->renameLayer(i, item->text().toStdString())) layersEdited(tr("Renamed"));
  });
  layers_dock_->setWidget(box);
  layers_dock_->setMinimumWidth(200);
  addDockWidget(Qt::RightDockWidgetArea, layers_dock_);
}

void MainWindow::updateLayersPanel() {
  if (!layers_list_) return;
  updating_layers_ = true;
  const int n = static_cast<int>(session_->layerCount());
  const int cur = session_->currentLayer();
  layers_list_->clear();
  for (int i = n - 1; i >= 0; --i) {
    const LayerInfo l = session_->layer(static_cast<std::size_t>(i));
    auto* item = new QListWidgetItem(q(l.name));
    item->setFlags(Qt::ItemIsSelectable | Qt::ItemIsEnabled | Qt::ItemIsUserCheckable | Qt::ItemIsEditable);
    item->setCheckState(l.visible ? Qt::Checked : Qt::Unchecked);
    if (l.opacity < 1.f) item->setText(tr("%1 (%2%)").arg(q(l.name)).arg(std::lround(l.opacity * 100)));
    if (i == 0) item->setToolTip(session_->background().photo.empty() ? tr("The paper") : tr("The photo (paint smears it when painted on here)"));
    layers_list_->addItem(item);
  }
  layers_list_->setCurrentRow(n - 1 - cur);
  layer_opacity_->setValue(static_cast<int>(std::lround(session_->layer(cur).opacity * 100)));
  delete_layer_->setEnabled(cur >= 1);
  layer_up_->setEnabled(cur >= 1 && cur < n - 1);
  layer_down_->setEnabled(cur >= 2);
  updating_layers_ = false;
}

void MainWindow::layersEdited(const QString& what) {
  refreshAll();
  noteChange();
  say(tr("%1: %2 (Undo brings it back)").arg(what, q(session_->layer(session_->currentLayer()).name)));
}

void MainWindow::addLayer() {
  session_->addLayer();
  layersEdited(tr("Added"));
}

bool MainWindow::deleteLayer() {
  const int cur = session_->currentLayer();
  const std::string name = session_->layer(cur).name;
  if (!session_->removeLayer(cur)) {
    say(tr("The background layer cannot be deleted"), true);
    return false;
  }
  selectStroke(-1);
  refreshAll();
  noteChange();
  say(tr("Deleted %1 and its strokes (Undo brings it back)").arg(q(name)));
  return true;
}

bool MainWindow::moveLayer(int delta) {
  const int cur = session_->currentLayer();
  if (!session_->moveLayer(cur, cur + delta)) return false;
  layersEdited(delta > 0 ? tr("Moved up") : tr("Moved down"));
  return true;
}

void MainWindow::setLayerOpacity(int percent) {
  if (updating_layers_) return;
  if (session_->setLayerOpacity(session_->currentLayer(), static_cast<float>(percent) / 100.f))
    layersEdited(tr("Opacity %1%").arg(percent));
}

void MainWindow::buildStrokePanel() {
  stroke_dock_ = new QDockWidget(tr("Stroke"), this);
  stroke_dock_->setObjectName("strokePanel");
  auto* box = new QWidget;
  auto* layout = new QVBoxLayout(box);
  stroke_label_ = new QLabel(tr("Pick a stroke (K, then click it) to see the exemplar pieces that made it."));
  stroke_label_->setWordWrap(true);
  layout->addWidget(stroke_label_);
  pieces_ = new QListWidget;
  pieces_->setObjectName("pieces");
  pieces_->setIconSize(QSize(120, 72));
  pieces_->setViewMode(QListView::ListMode);
  layout->addWidget(pieces_, 1);
  auto* reroll = new QToolButton;
  reroll->setDefaultAction(reroll_action_);
  reroll->setToolButtonStyle(Qt::ToolButtonTextOnly);
  layout->addWidget(reroll);
  stroke_dock_->setWidget(box);
  stroke_dock_->setMinimumWidth(240);
  addDockWidget(Qt::RightDockWidgetArea, stroke_dock_);
  stroke_dock_->hide();
}

namespace {

// An exemplar's lightness from the library file, as a thumbnail with the piece's stretch of
// samples marked along its length (the samples run along the spine, roughly its long side).
QIcon pieceIcon(const fs::path& library, std::int64_t exemplar_id, float first, float last, int samples,
                QHash<qint64, QImage>& cache) {
  QImage base;
  if (auto it = cache.find(exemplar_id); it != cache.end()) {
    base = *it;
  } else {
    try {
      const db::Library lib = db::Library::open(library, db::OpenMode::ReadOnly);
      const cv::Mat L16 = lib.derivedImage(exemplar_id, runtime::derived::kLightness);
      if (!L16.empty()) {
        cv::Mat L8, small;
        L16.convertTo(L8, CV_8U, 255.0 / 65535.0);
        const double f = std::min(120.0 / L8.cols, 72.0 / L8.rows);
        cv::resize(L8, small, cv::Size(), f, f, cv::INTER_AREA);
        base = QImage(small.data, small.cols, small.rows, static_cast<qsizetype>(small.step), QImage::Format_Grayscale8)
                   .convertToFormat(QImage::Format_RGB32);
      }
    } catch (const std::exception&) {
    }
    cache.insert(exemplar_id, base);
  }
  if (base.isNull()) {
    base = QImage(120, 24, QImage::Format_RGB32);
    base.fill(QColor(230, 230, 230));
  }
  QImage img = base.copy();
  QPainter p(&img);
  const bool wide = img.width() >= img.height();
  const double a = samples > 1 ? std::clamp(first / (samples - 1), 0.f, 1.f) : 0.0;
  const double b = samples > 1 ? std::clamp(last / (samples - 1), 0.f, 1.f) : 1.0;
  const QColor band(230, 80, 20, 90);
  if (wide)
    p.fillRect(QRectF(std::min(a, b) * img.width(), 0, std::abs(b - a) * img.width() + 1, img.height()), band);
  else
    p.fillRect(QRectF(0, std::min(a, b) * img.height(), img.width(), std::abs(b - a) * img.height() + 1), band);
  return QIcon(QPixmap::fromImage(img));
}

}  // namespace

void MainWindow::selectStroke(int entry) {
  selected_ = entry >= 0 && static_cast<std::size_t>(entry) < session_->strokeCount() ? entry : -1;
  showStrokePanel();
  updateControls();
}

void MainWindow::showStrokePanel() {
  pieces_->clear();
  if (selected_ < 0) {
    stroke_label_->setText(tr("Pick a stroke (K, then click it) to see the exemplar pieces that made it."));
    return;
  }
  const StrokeInfo& info = session_->info(static_cast<std::size_t>(selected_));
  stroke_label_->setText(tr("Stroke %1: %2 with %3, seed %4; %5 piece(s) from the medium's exemplars")
                             .arg(selected_)
                             .arg(q(info.tool), q(info.medium))
                             .arg(info.seed)
                             .arg(info.segments.size()));
  std::vector<runtime::ExemplarSummary> summaries;
  try {
    if (session_->hasLibrary() && !info.medium.empty()) summaries = session_->library()->medium(info.medium).exemplars();
  } catch (const std::exception&) {
  }
  static QHash<qint64, QImage> cache;  // per library file and id: cleared when the library changes
  static fs::path cached_for;
  if (cached_for != session_->libraryFile()) {
    cache.clear();
    cached_for = session_->libraryFile();
  }
  for (const runtime::SegmentTrace& seg : info.segments) {
    int samples = 0;
    for (const auto& e : summaries)
      if (e.id == seg.exemplar_id) samples = e.samples;
    auto* item = new QListWidgetItem(
        pieceIcon(session_->libraryFile(), seg.exemplar_id, seg.exemplar_first, seg.exemplar_last, samples, cache),
        tr("%1 (id %2)\nstroke samples %3-%4 <- exemplar %5-%6, scale %7")
            .arg(q(seg.exemplar))
            .arg(seg.exemplar_id)
            .arg(seg.query_first)
            .arg(seg.query_last)
            .arg(seg.exemplar_first, 0, 'f', 1)
            .arg(seg.exemplar_last, 0, 'f', 1)
            .arg(seg.scale, 0, 'f', 2));
    item->setData(Qt::UserRole, QVariant::fromValue<qlonglong>(seg.exemplar_id));
    pieces_->addItem(item);
  }
  stroke_dock_->show();
}

void MainWindow::pickStrokeAt(const QPointF& p) {
  const cv::Point at(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  const int entry = session_->strokeAt(at);
  selectStroke(entry);
  // The picked stroke's outline of changed pixels, shown until the next edit.
  say(entry < 0 ? tr("No stroke there") : tr("Stroke %1 selected: Ctrl+R rerolls it").arg(entry));
}

bool MainWindow::rerollSelected() {
  if (selected_ < 0) {
    say(tr("Pick a stroke first (K, then click it)"), true);
    return false;
  }
  std::string error;
  QApplication::setOverrideCursor(Qt::WaitCursor);
  const std::uint64_t seed = session_->freshSeed();
  const bool ok = session_->reroll(static_cast<std::size_t>(selected_), seed, &error);
  QApplication::restoreOverrideCursor();
  if (!ok) {
    say(tr("Not rerolled: %1").arg(q(error)), true);
    return false;
  }
  refreshAll();
  noteChange();
  say(tr("Stroke %1 rerolled with seed %2 (Undo brings the old one back)").arg(selected_).arg(seed));
  return true;
}

bool MainWindow::repaintInMedium(const QString& m, bool all) {
  std::vector<std::size_t> which;
  if (!all && selected_ >= 0) which.push_back(static_cast<std::size_t>(selected_));
  std::string error;
  QApplication::setOverrideCursor(Qt::WaitCursor);
  const bool ok = session_->repaintInMedium(m.toStdString(), which, &error);
  QApplication::restoreOverrideCursor();
  if (!ok) {
    say(tr("Not repainted: %1").arg(q(error)), true);
    return false;
  }
  refreshAll();
  noteChange();
  say(which.empty() ? tr("Every paint stroke repainted in %1 (Undo brings the old ones back)").arg(m)
                    : tr("Stroke %1 repainted in %2").arg(selected_).arg(m));
  return true;
}

}  // namespace realbrush::app
