#include "realbrush/studio/studio_window.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QButtonGroup>
#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QFileInfo>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QInputDialog>
#include <QHeaderView>
#include <QIcon>
#include <QKeySequence>
#include <QKeyEvent>
#include <QLabel>
#include <QLineEdit>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QPainter>
#include <QPixmap>
#include <QProgressBar>
#include <QPushButton>
#include <QRadioButton>
#include <QScrollArea>
#include <QSlider>
#include <QSpinBox>
#include <QTabWidget>
#include <QStandardItemModel>
#include <QSplitter>
#include <QStatusBar>
#include <QTimer>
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
#include "realbrush/studio/batch_view.hpp"
#include "realbrush/studio/calibrate_view.hpp"
#include "realbrush/studio/capture_view.hpp"
#include "realbrush/studio/import_view.hpp"
#include "realbrush/studio/library_view.hpp"
#include "realbrush/studio/overlay_view.hpp"
#include "realbrush/studio/split_view.hpp"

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
constexpr int kThumbWidth = 56, kThumbHeight = 36;  // the tree's thumbnails, px

// The footprint density's range (db refuses values outside it) and its slider: log scale,
// so 0.03..0.2, where the sample media's trails end, gets half the slider's travel.
constexpr double kFootprintMin = 0.01, kFootprintMax = 0.5;
constexpr int kFootprintSteps = 400;

/// A derived image of the exemplar as an 8-bit mask (attenuation: 0..1 as 0..255), or empty.
cv::Mat derivedMask8(const db::Library& lib, std::int64_t id, const char* name) {
  try {
    cv::Mat m = lib.derivedImage(id, name);
    if (m.empty()) return {};
    if (m.channels() != 1) return {};
    if (m.depth() == CV_16U) m.convertTo(m, CV_8U, 1.0 / 257.0);
    else if (m.depth() != CV_8U) return {};
    return m;
  } catch (const std::exception&) {
    return {};  // not derived (yet): the brush starts elsewhere
  }
}

struct DerivedMasks {
  cv::Mat f, b, att;
};
DerivedMasks derivedMasks(const db::Library& lib, std::int64_t id, db::Role role) {
  namespace rd = runtime::derived;
  DerivedMasks d;
  if (role == db::Role::Shape) return d;
  d.f = derivedMask8(lib, id, rd::kForegroundMask);
  d.b = derivedMask8(lib, id, rd::kBackgroundMask);
  if (role == db::Role::Smudge) d.att = derivedMask8(lib, id, rd::kAttenuation);
  return d;
}

const QColor kShapeTint(0, 200, 255), kForegroundTint(255, 40, 40), kBackgroundTint(40, 110, 255),
    kAttenuationTint(255, 200, 0);

QColor tintOf(MaskLayer l) {
  switch (l) {
    case MaskLayer::Shape: return kShapeTint;
    case MaskLayer::Foreground: return kForegroundTint;
    case MaskLayer::Background: return kBackgroundTint;
    case MaskLayer::Attenuation: return kAttenuationTint;
  }
  return kShapeTint;
}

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
  std::optional<std::int64_t> before_id;
  cv::Mat before;           // the whole "before" capture, BGR, when the pair has one
  std::optional<cv::Point2f> auto_before_offset;  // extraction's own registration, at the region's centre
  db::Role role = db::Role::Shape;
  DerivedMasks derived;     // when extracted
  QString error;
};

/// The tree's thumbnails: each exemplar's region, scaled down (one decode per capture).
struct Thumbnails {
  std::uint64_t generation = 0;
  std::vector<std::pair<std::int64_t, QImage>> images;
};

struct Extracted {
  annotate::ExemplarOutcome outcome;
  bool kept_good = false;  ///< it failed, and the library keeps the earlier good extraction
  cv::Mat overlay;
  DerivedMasks derived;
  QString error;  // the library could not be written (not an extraction failure)
  double seconds = 0;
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
constexpr int kNudgeCommand = 2;  // arrow-key nudges of the before photo
constexpr int kFootprintCommand = 3;  // footprint density moves (slider drag, spin box steps)

// --- window -------------------------------------------------------------------------------

StudioWindow::StudioWindow(QWidget* parent) : QMainWindow(parent) {
  pool_.setMaxThreadCount(2);
  undo_ = new QUndoStack(this);
  buildUi();
  connect(undo_, &QUndoStack::cleanChanged, this, [this] { updateTitle(); updateControls(); });
  updateControls();
  updateTitle();
  resize(1400, 900);
  onViewChanged();
  say(tr("Create a media library (File > New library) or open one (File > Open library)."));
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
  tree_->setIconSize(QSize(kThumbWidth, kThumbHeight));
  tree_->installEventFilter(this);
  connect(tree_, &QTreeWidget::currentItemChanged, this, &StudioWindow::onTreeSelection);
  filter_ = new QLineEdit;
  filter_->setObjectName(QStringLiteral("exemplarFilter"));
  filter_->setPlaceholderText(tr("Filter: name, role or state (failed, suspect...)"));
  filter_->setClearButtonEnabled(true);
  connect(filter_, &QLineEdit::textChanged, this, &StudioWindow::filterTree);
  auto* left = new QWidget;
  auto* ll = new QVBoxLayout(left);
  ll->setContentsMargins(0, 0, 0, 0);
  ll->addWidget(filter_);
  ll->addWidget(tree_, 1);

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
    // Painted overrides stay where they were painted on the photo.
    for (MaskLayer l : {MaskLayer::Shape, MaskLayer::Foreground, MaskLayer::Background, MaskLayer::Attenuation})
      m.maskOf(l) = refitMask(marks_.maskOf(l), marks_.region, r);
    editMarks(m, tr("Set region"));
  });
  connect(view_, &MarkView::maskPainted, this, &StudioWindow::onMaskPainted);
  connect(view_, &MarkView::beforeMoved, this, &StudioWindow::onBeforeMoved);
  connect(view_, &MarkView::brushRadiusChanged, this, [this](double r) {
    const QSignalBlocker b(radius_box_);
    radius_box_->setValue(static_cast<int>(std::lround(r)));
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
  threshold_label_->setWordWrap(true);
  mask_box_ = new QCheckBox(tr("Show mask"));
  mask_box_->setChecked(true);
  connect(mask_box_, &QCheckBox::toggled, view_, &MarkView::setMaskVisible);
  ml->addWidget(auto_box_);
  ml->addWidget(threshold_slider_);
  ml->addWidget(threshold_label_);
  ml->addWidget(mask_box_);
  pl->addWidget(mask_group);

  // Smudge pairs only: where the automatic F's trail ends (Annotation::footprint_density).
  footprint_group_ = new QGroupBox(tr("Footprint (trail end)"));
  const QString fp_tip =
      tr("Smudge pairs: where the finger's trail ends. Past the background stroke B, the automatic "
         "foreground F is where the pigment the finger laid down is denser than this fraction of B's "
         "full density. Higher ends the trail sooner; lower runs it on (too high leaves no trail and "
         "extraction fails saying so). Inside B, F is the band the finger swept whatever this value. "
         "Not used when F is painted (a painted F override wins). Extract to see the trail.");
  footprint_group_->setToolTip(fp_tip);
  auto* fl = new QVBoxLayout(footprint_group_);
  footprint_auto_box_ = new QCheckBox(tr("Automatic (default %1)").arg(defaultFootprintDensity(), 0, 'f', 2));
  footprint_auto_box_->setChecked(true);
  footprint_auto_box_->setToolTip(tr("Unset: extraction uses its default, ExtractParams::footprint_density = %1")
                                      .arg(defaultFootprintDensity(), 0, 'f', 2));
  connect(footprint_auto_box_, &QCheckBox::toggled, this, [this](bool on) {
    if (on) setFootprintDensity(std::nullopt);
    else setFootprintDensity(footprintDensity());
  });
  footprint_slider_ = new QSlider(Qt::Horizontal);
  footprint_slider_->setRange(0, kFootprintSteps);
  footprint_slider_->setToolTip(fp_tip);
  connect(footprint_slider_, &QSlider::valueChanged, this, [this](int v) {
    if (!current_ || v == footprintSliderValue(footprintDensity())) return;  // echo of updateControls
    setFootprintDensity(footprintOfSlider(v));
  });
  footprint_spin_ = new QDoubleSpinBox;
  footprint_spin_->setRange(kFootprintMin, kFootprintMax);
  footprint_spin_->setDecimals(3);
  footprint_spin_->setSingleStep(0.005);
  footprint_spin_->setKeyboardTracking(false);  // typing "0.15" is one value, not 0.1 then 0.15
  footprint_spin_->setPrefix(tr("density "));
  footprint_spin_->setToolTip(fp_tip);
  connect(footprint_spin_, &QDoubleSpinBox::valueChanged, this, [this](double v) {
    if (!current_ || std::abs(v - footprintDensity()) < 0.5e-3) return;  // echo of updateControls
    setFootprintDensity(v);
  });
  footprint_label_ = new QLabel;
  footprint_label_->setWordWrap(true);
  footprint_label_->setTextFormat(Qt::PlainText);
  footprint_label_->setToolTip(fp_tip);
  fl->addWidget(footprint_auto_box_);
  fl->addWidget(footprint_slider_);
  fl->addWidget(footprint_spin_);
  fl->addWidget(footprint_label_);
  pl->addWidget(footprint_group_);

  auto* brush_group = new QGroupBox(tr("Mask override (brush, B)"));
  auto* bl = new QVBoxLayout(brush_group);
  layer_combo_ = new QComboBox;
  layer_combo_->addItem(tr("Shape mask"), int(MaskLayer::Shape));
  layer_combo_->addItem(tr("Foreground F"), int(MaskLayer::Foreground));
  layer_combo_->addItem(tr("Background B"), int(MaskLayer::Background));
  layer_combo_->addItem(tr("Attenuation (smudge)"), int(MaskLayer::Attenuation));
  layer_combo_->setToolTip(tr("Which mask the brush edits"));
  connect(layer_combo_, &QComboBox::activated, this,
          [this](int i) { setMaskLayer(static_cast<MaskLayer>(layer_combo_->itemData(i).toInt())); });
  paint_button_ = new QRadioButton(tr("Paint"));
  erase_button_ = new QRadioButton(tr("Erase"));
  paint_button_->setChecked(true);
  paint_button_->setToolTip(tr("Left drag paints, right drag erases (X swaps)"));
  auto* pe_group = new QButtonGroup(brush_group);
  pe_group->addButton(paint_button_);
  pe_group->addButton(erase_button_);
  connect(erase_button_, &QRadioButton::toggled, this, [this](bool on) { setBrushErase(on); });
  auto* pe_row = new QHBoxLayout;
  pe_row->addWidget(paint_button_);
  pe_row->addWidget(erase_button_);
  radius_box_ = new QSpinBox;
  radius_box_->setRange(1, 200);
  radius_box_->setValue(6);
  radius_box_->setPrefix(tr("radius "));
  radius_box_->setSuffix(tr(" px"));
  radius_box_->setToolTip(tr("Brush radius in photo px (Ctrl+wheel over the photo)"));
  connect(radius_box_, &QSpinBox::valueChanged, this, [this](int v) { setBrushRadius(v); });
  level_box_ = new QSpinBox;
  level_box_->setRange(1, 255);
  level_box_->setValue(255);
  level_box_->setPrefix(tr("level "));
  level_box_->setToolTip(tr("Attenuation painted, 1..255 = 0..1 (the attenuation mask is grey)"));
  connect(level_box_, &QSpinBox::valueChanged, view_, &MarkView::setBrushValue);
  auto* rl_row = new QHBoxLayout;
  rl_row->addWidget(radius_box_);
  rl_row->addWidget(level_box_);
  clear_override_button_ = new QPushButton(tr("Clear override"));
  clear_override_button_->setToolTip(tr("Back to the automatic mask for this layer"));
  connect(clear_override_button_, &QPushButton::clicked, this, &StudioWindow::clearMaskOverride);
  override_label_ = new QLabel;
  override_label_->setWordWrap(true);
  bl->addWidget(layer_combo_);
  bl->addLayout(pe_row);
  bl->addLayout(rl_row);
  bl->addWidget(clear_override_button_);
  bl->addWidget(override_label_);
  pl->addWidget(brush_group);

  before_group_ = new QGroupBox(tr("Before photo (align, A)"));
  auto* bfl = new QVBoxLayout(before_group_);
  before_show_box_ = new QCheckBox(tr("Show over the region"));
  before_show_box_->setChecked(true);
  before_opacity_slider_ = new QSlider(Qt::Horizontal);
  before_opacity_slider_->setRange(0, 100);
  before_opacity_slider_->setValue(50);
  before_opacity_slider_->setToolTip(tr("0: this photo only, 100: the before photo only"));
  before_diff_box_ = new QCheckBox(tr("Difference (aligned = dark)"));
  const auto showBefore = [this] {
    view_->setBeforeOpacity(before_show_box_->isChecked() ? before_opacity_slider_->value() / 100.0 : 0.0);
    view_->setBeforeDifference(before_diff_box_->isChecked());
  };
  connect(before_show_box_, &QCheckBox::toggled, this, showBefore);
  connect(before_opacity_slider_, &QSlider::valueChanged, this, showBefore);
  connect(before_diff_box_, &QCheckBox::toggled, this, showBefore);
  before_label_ = new QLabel;
  before_label_->setWordWrap(true);
  before_reset_button_ = new QPushButton(tr("Reset alignment"));
  before_reset_button_->setToolTip(tr("Back to the automatic (ORB) registration at extraction"));
  connect(before_reset_button_, &QPushButton::clicked, this, &StudioWindow::resetBeforeAlignment);
  bfl->addWidget(before_show_box_);
  bfl->addWidget(before_opacity_slider_);
  bfl->addWidget(before_diff_box_);
  bfl->addWidget(before_label_);
  bfl->addWidget(before_reset_button_);
  pl->addWidget(before_group_);

  extract_button_ = new QPushButton(tr("Extract"));
  extract_button_->setToolTip(tr("Save the marks and extract this exemplar (Ctrl+E)"));
  connect(extract_button_, &QPushButton::clicked, this, &StudioWindow::extract);
  save_button_ = new QPushButton(tr("Save marks"));
  connect(save_button_, &QPushButton::clicked, this, &StudioWindow::save);
  accept_button_ = new QPushButton(tr("Accept suspect"));
  accept_button_->setObjectName(QStringLiteral("acceptSuspect"));
  accept_button_->setToolTip(tr("Its quality figures are over a limit (the reason is below): paint with it anyway"));
  accept_button_->setVisible(false);
  connect(accept_button_, &QPushButton::clicked, this, &StudioWindow::acceptSuspect);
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
  result_->setMinimumHeight(4 * result_->fontMetrics().lineSpacing());
  pl->addStretch(1);

  auto* split = new QSplitter(Qt::Horizontal);
  split->addWidget(left);
  split->addWidget(centre);
  // The marks' controls scroll rather than squeeze when the window is short; Extract, Save
  // and the result stay in view below them.
  auto* panel_scroll = new QScrollArea;
  panel_scroll->setWidget(panel);
  panel_scroll->setWidgetResizable(true);
  panel_scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  panel_scroll->setFrameShape(QFrame::NoFrame);
  auto* side = new QWidget;
  side->setMinimumWidth(260);
  side->setMaximumWidth(340);
  auto* sdl = new QVBoxLayout(side);
  sdl->setContentsMargins(0, 0, 0, 0);
  sdl->addWidget(panel_scroll, 1);
  auto* actions = new QVBoxLayout;
  actions->setContentsMargins(9, 0, 9, 9);
  actions->addWidget(extract_button_);
  actions->addWidget(save_button_);
  actions->addWidget(accept_button_);
  actions->addWidget(busy_);
  actions->addWidget(result_);
  sdl->addLayout(actions);
  split->addWidget(side);
  split->setStretchFactor(0, 0);
  split->setStretchFactor(1, 1);
  split->setStretchFactor(2, 0);
  split->setSizes({330, 840, 260});

  library_view_ = new LibraryView;
  import_view_ = new ImportView;
  capture_view_ = new CaptureView;
  split_view_ = new SplitView;
  calibrate_view_ = new CalibrateView;
  batch_view_ = new BatchView;
  views_ = new QTabWidget;
  views_->setObjectName(QStringLiteral("views"));
  views_->setDocumentMode(true);
  views_->addTab(library_view_, tr("Library"));
  views_->addTab(import_view_, tr("Import"));
  views_->addTab(capture_view_, tr("Capture"));
  views_->addTab(calibrate_view_, tr("Calibrate"));
  views_->addTab(split_view_, tr("Split"));
  views_->addTab(batch_view_, tr("Batch"));
  views_->addTab(split, tr("Annotate"));
  views_->setTabToolTip(0, tr("New, open and recent libraries; the media and what they hold"));
  views_->setTabToolTip(1, tr("Photo files and folders into a medium"));
  views_->setTabToolTip(2, tr("A tethered camera or webcam: live view, capture, timed series"));
  views_->setTabToolTip(3, tr("White card or blank sheet, then the marker sheet: gains, flat field, rectification"));
  views_->setTabToolTip(4, tr("A sheet photo's strokes as proposed exemplars: drop, accept"));
  views_->setTabToolTip(5, tr("Extract all in the background; the failed and suspect ones listed"));
  views_->setTabToolTip(6, tr("Mark and extract the exemplars"));
  setCentralWidget(views_);
  connect(views_, &QTabWidget::currentChanged, this, &StudioWindow::onViewChanged);
  connect(library_view_, &LibraryView::newRequested, this, &StudioWindow::newLibraryDialog);
  connect(library_view_, &LibraryView::newMediumRequested, this, &StudioWindow::newMediumDialog);
  connect(library_view_, &LibraryView::openRequested, this, [this](const QString& f) {
    if (f.isEmpty()) openLibraryDialog();
    else openLibrary(f);
  });
  connect(import_view_, &ImportView::importFinished, this, [this](int imported, int dups, int failed) {
    refreshLibrary();
    say(tr("Import: %1 imported, %2 duplicates, %3 failed.").arg(imported).arg(dups).arg(failed), failed > 0);
  });
  connect(capture_view_, &CaptureView::photoStored, this, [this](std::int64_t) {
    if (lib_) library_view_->setLibrary(libraryFile());
  });
  connect(calibrate_view_, &CalibrateView::calibrationStored, this, [this](std::int64_t id) {
    capture_view_->setCalibration(id);
    say(tr("Calibration %1 stored; the Capture view records it with each photo.").arg(id));
  });
  connect(batch_view_, &BatchView::openExemplar, this, [this](std::int64_t id) { selectExemplar(id); });
  connect(batch_view_, &BatchView::finished, this, [this](int extracted, int suspect, int failed) {
    // The exemplar shown was extracted again from its saved marks: show what is stored now.
    if (current_ && !dirty()) {
      try {
        current_ = lib_->exemplar(current_->id);
        showStateResult();
        startPrepare(current_->state == db::ExemplarState::Extracted || current_->state == db::ExemplarState::Suspect);
      } catch (const std::exception& e) {
        say(q(e.what()), true);
      }
    }
    refreshLibrary();
    const int left = batch_view_->notDone();
    say(tr("Batch: %1 extracted, %2 suspect, %3 failed.").arg(extracted).arg(suspect).arg(failed) +
            (left > 0 ? tr(" Cancelled: %1 not extracted, left as they were.").arg(left) : QString()),
        failed > 0);
  });
  connect(split_view_, &SplitView::accepted, this, [this](const std::vector<std::int64_t>& ids) {
    refreshLibrary();
    say(tr("Split: %1 exemplars stored; draw or suggest their spines, then Extract.").arg(ids.size()));
    if (!ids.empty()) selectExemplar(ids.front());
  });

  // Menus and tool bar.
  auto* open = new QAction(tr("&Open library..."), this);
  open->setShortcut(QKeySequence::Open);
  connect(open, &QAction::triggered, this, &StudioWindow::openLibraryDialog);
  auto* create = new QAction(tr("&New library..."), this);
  create->setShortcut(QKeySequence::New);
  connect(create, &QAction::triggered, this, &StudioWindow::newLibraryDialog);
  auto* new_medium = new QAction(tr("New &medium..."), this);
  connect(new_medium, &QAction::triggered, this, &StudioWindow::newMediumDialog);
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
  file->addAction(create);
  file->addAction(open);
  recent_menu_ = file->addMenu(tr("Open &recent"));
  recent_menu_->setObjectName(QStringLiteral("recentMenu"));
  connect(recent_menu_, &QMenu::aboutToShow, this, &StudioWindow::fillRecentMenu);
  file->addAction(new_medium);
  file->addSeparator();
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
  tool_group_ = tools;
  draw_action_ = new QAction(tr("&Draw spine"), tools);
  draw_action_->setShortcut(QKeySequence(tr("D")));
  draw_action_->setToolTip(tr("Drag along the stroke from its start to its end (D)"));
  move_action_ = new QAction(tr("&Move points"), tools);
  move_action_->setShortcut(QKeySequence(tr("M")));
  move_action_->setToolTip(tr("Drag a spine point (M)"));
  region_action_ = new QAction(tr("&Region"), tools);
  region_action_->setShortcut(QKeySequence(tr("R")));
  region_action_->setToolTip(tr("Drag the exemplar's rectangle (R)"));
  brush_action_ = new QAction(tr("&Brush mask"), tools);
  brush_action_->setShortcut(QKeySequence(tr("B")));
  brush_action_->setToolTip(tr("Paint the mask override: left drag paints, right drag erases, Ctrl+wheel sizes (B)"));
  align_action_ = new QAction(tr("&Align before photo"), tools);
  align_action_->setShortcut(QKeySequence(tr("A")));
  align_action_->setToolTip(tr("Drag the before photo over this one; arrow keys nudge 1 px, Shift 10 px (A)"));
  auto* swap = new QAction(tr("Paint/erase swap"), this);
  swap->setShortcut(QKeySequence(tr("X")));
  connect(swap, &QAction::triggered, this, [this] { setBrushErase(!view_->brushErase()); });
  addAction(swap);
  for (QAction* a : {draw_action_, move_action_, region_action_, brush_action_, align_action_}) a->setCheckable(true);
  draw_action_->setChecked(true);
  connect(draw_action_, &QAction::triggered, this, [this] { setTool(MarkTool::DrawSpine); });
  connect(move_action_, &QAction::triggered, this, [this] { setTool(MarkTool::MovePoints); });
  connect(region_action_, &QAction::triggered, this, [this] { setTool(MarkTool::Region); });
  connect(brush_action_, &QAction::triggered, this, [this] { setTool(MarkTool::Brush); });
  connect(align_action_, &QAction::triggered, this, [this] { setTool(MarkTool::AlignBefore); });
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
  marks_bar_ = bar;
  bar->setObjectName(QStringLiteral("marks"));
  bar->addAction(open);
  bar->addAction(save_action_);
  bar->addSeparator();
  bar->addActions(tools->actions());
  bar->addSeparator();
  // Fixed labels in the tool bar: the menu's say what they undo, which would crowd it.
  auto* bar_undo = bar->addAction(tr("Undo"), undo_, &QUndoStack::undo);
  auto* bar_redo = bar->addAction(tr("Redo"), undo_, &QUndoStack::redo);
  bar_undo->setEnabled(false);
  bar_redo->setEnabled(false);
  connect(undo_, &QUndoStack::canUndoChanged, bar_undo, &QAction::setEnabled);
  connect(undo_, &QUndoStack::canRedoChanged, bar_redo, &QAction::setEnabled);
  connect(undo_, &QUndoStack::undoTextChanged, bar_undo, [bar_undo](const QString& t) { bar_undo->setToolTip(tr("Undo %1").arg(t)); });
  bar->addSeparator();
  bar->addAction(fit);
  bar->addAction(zin);
  bar->addAction(zout);
  bar->addSeparator();
  bar->addAction(extract_action_);

  QMenu* viewsm = menuBar()->addMenu(tr("V&iews"));
  const char* names[] = {"&Library", "&Import", "&Capture", "Ca&librate", "&Split", "&Batch", "&Annotate"};
  for (int i = 0; i < 7; ++i) {
    QAction* a = viewsm->addAction(tr(names[i]), this, [this, i] { views_->setCurrentIndex(i); });
    a->setShortcut(QKeySequence(Qt::ALT | Qt::Key(Qt::Key_1 + i)));
  }

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  shortcuts_action_ = help->addAction(tr("&Keyboard shortcuts"), this, &StudioWindow::showShortcuts);
  shortcuts_action_->setObjectName(QStringLiteral("helpShortcuts"));
  shortcuts_action_->setShortcut(QKeySequence::HelpContents);
  shortcuts_action_->setData(shortcutsText());
  help->addAction(tr("&About"), this, [this] {
    QMessageBox::about(this, tr("About rb-annotate-studio"),
                       tr("rb-annotate-studio: turn photographs of real media into RealBrush exemplars.\n"
                          "Extraction is the code `rb-annotate extract` runs (realbrush::annotate)."));
  });
}

QString StudioWindow::shortcutsText() const {
  QStringList lines;
  for (QAction* a : findChildren<QAction*>()) {
    if (a->shortcut().isEmpty() || a == shortcuts_action_) continue;
    QString name = a->text();
    name.remove(QLatin1Char('&'));
    if (name.endsWith(QLatin1String("..."))) name.chop(3);
    const QString line = tr("%1\t%2").arg(a->shortcut().toString(QKeySequence::NativeText), name);
    if (!lines.contains(line)) lines << line;
  }
  lines << tr("Wheel\tZoom the photo or the overlay about the cursor")
        << tr("Middle drag\tPan the photo (left drag pans the overlay)")
        << tr("Ctrl+Wheel\tBrush radius (Brush mask tool)")
        << tr("Right drag\tErase (Brush mask tool)")
        << tr("Arrows, Shift+Arrows\tNudge the before photo 1 px, 10 px (Align tool)")
        << tr("Double click overlay\tOverlay 1:1 / fit");
  return lines.join(QLatin1Char('\n'));
}

void StudioWindow::showShortcuts() {
  QMessageBox box(QMessageBox::NoIcon, tr("Keyboard shortcuts"), QString(), QMessageBox::Close, this);
  box.setObjectName(QStringLiteral("shortcutsBox"));
  QString html = QStringLiteral("<table cellspacing=4>");
  for (const QString& l : shortcutsText().split(QLatin1Char('\n'))) {
    const QStringList kv = l.split(QLatin1Char('\t'));
    html += QStringLiteral("<tr><td><b>%1</b></td><td>%2</td></tr>").arg(kv.value(0).toHtmlEscaped(), kv.value(1).toHtmlEscaped());
  }
  box.setText(html + QStringLiteral("</table><p>One-letter tools work while the photo (not the tree or a text box) has the keyboard.</p>"));
  box.exec();
}

bool StudioWindow::eventFilter(QObject* watched, QEvent* e) {
  if (watched == tree_ && e->type() == QEvent::ShortcutOverride) {
    // Plain letters go to the tree's keyboard search, not to the tools' shortcuts.
    auto* k = static_cast<QKeyEvent*>(e);
    const auto mods = k->modifiers() & ~(Qt::ShiftModifier | Qt::KeypadModifier);
    if (mods == Qt::NoModifier && !k->text().isEmpty() && k->text().at(0).isPrint()) {
      e->accept();
      return true;
    }
  }
  return QMainWindow::eventFilter(watched, e);
}

void StudioWindow::filterTree(const QString& text) {
  const QString t = text.trimmed();
  for (int i = 0; i < tree_->topLevelItemCount(); ++i) {
    QTreeWidgetItem* m = tree_->topLevelItem(i);
    int shown = 0;
    for (int j = 0; j < m->childCount(); ++j) {
      QTreeWidgetItem* c = m->child(j);
      const bool match = t.isEmpty() || c->text(0).contains(t, Qt::CaseInsensitive) ||
                         c->text(1).contains(t, Qt::CaseInsensitive) || c->text(2).contains(t, Qt::CaseInsensitive) ||
                         m->text(0).contains(t, Qt::CaseInsensitive);
      c->setHidden(!match);
      shown += match;
    }
    m->setHidden(shown == 0 && !t.isEmpty());
  }
}

void StudioWindow::showView(View v) { views_->setCurrentIndex(static_cast<int>(v)); }

StudioWindow::View StudioWindow::currentView() const { return static_cast<View>(views_->currentIndex()); }

void StudioWindow::onViewChanged() {
  // The marks' tools and their one-letter shortcuts belong to the Annotate view.
  const bool annotate = currentView() == View::Annotate;
  marks_bar_->setVisible(annotate);
  tool_group_->setEnabled(annotate);
  for (QAction* a : actions()) a->setEnabled(annotate);  // window-level: X (paint/erase swap)
  if (currentView() == View::Library) {
    library_view_->refreshRecent();
    if (lib_) library_view_->setLibrary(libraryFile());
  }
  // Photos captured or imported since: in the filmstrips.
  if (lib_ && currentView() == View::Split) split_view_->setLibrary(libraryFile());
  if (lib_ && currentView() == View::Calibrate && !calibrate_view_->busy()) calibrate_view_->setLibrary(libraryFile());
  if (lib_ && currentView() == View::Import && !import_view_->busy()) import_view_->setLibrary(libraryFile());
}

void StudioWindow::fillRecentMenu() {
  recent_menu_->clear();
  const QStringList files = LibraryView::recentLibraries();
  if (files.isEmpty()) recent_menu_->addAction(tr("(none yet)"))->setEnabled(false);
  for (const QString& f : files) recent_menu_->addAction(f, this, [this, f] { openLibrary(f); });
}

void StudioWindow::newLibraryDialog() {
  QString f = QFileDialog::getSaveFileName(this, tr("New media library"), QString(), tr("RealBrush libraries (*.rblib)"));
  if (f.isEmpty()) return;
  if (QFileInfo(f).suffix().isEmpty()) f += QStringLiteral(".rblib");
  if (newLibrary(f)) newMediumDialog();
  else QMessageBox::warning(this, tr("New library"), last_message_);
}

bool StudioWindow::newLibrary(const QString& file) {
  if (QFileInfo::exists(file)) {
    say(tr("Not created: %1 exists (Open library opens it).").arg(file), true);
    return false;
  }
  if (extracting_ || !confirmLeave(tr("creating another library"))) return false;
  try {
    db::Library::create(fs::path(file.toStdString()));
  } catch (const std::exception& e) {
    say(tr("Not created: %1").arg(q(e.what())), true);
    return false;
  }
  undo_->setClean();
  return openLibrary(file);
}

void StudioWindow::newMediumDialog() {
  if (!lib_) return;
  bool ok = false;
  const QString name = QInputDialog::getText(this, tr("New medium"),
                                             tr("Name of the medium (one physical paint or tool, e.g. oil, charcoal):"),
                                             QLineEdit::Normal, QString(), &ok);
  if (ok && !name.isEmpty()) addMedium(name);
}

std::optional<std::int64_t> StudioWindow::addMedium(const QString& name, const QString& description) {
  if (!lib_) return std::nullopt;
  const std::string n = name.trimmed().toStdString();
  if (const std::string problem = db::nameProblem(n); !problem.empty()) {
    say(tr("No medium added: %1").arg(q(problem)), true);
    return std::nullopt;
  }
  try {
    db::Medium m;
    m.name = n;
    m.description = description.toStdString();
    const std::int64_t id = lib_->addMedium(m);
    refreshLibrary();
    import_view_->selectMedium(name.trimmed());
    capture_view_->selectMedium(name.trimmed());
    split_view_->selectMedium(name.trimmed());
    calibrate_view_->selectMedium(name.trimmed());
    say(tr("Added the medium %1.").arg(name.trimmed()));
    return id;
  } catch (const std::exception& e) {
    say(tr("No medium added: %1").arg(q(e.what())), true);
    return std::nullopt;
  }
}

void StudioWindow::refreshLibrary() {
  if (!lib_) return;
  const QString f = libraryFile();
  library_view_->setLibrary(f);
  import_view_->setLibrary(f);
  capture_view_->setLibrary(f);
  split_view_->setLibrary(f);
  calibrate_view_->setLibrary(f);
  if (!batch_view_->busy()) batch_view_->setLibrary(f);
  fillTree();
  filterTree(filter_->text());
  if (current_) {
    reverting_selection_ = true;
    tree_->setCurrentItem(itemFor(current_->id));
    reverting_selection_ = false;
  }
  startThumbnails();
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
  before_capture_ = -1;
  before_photo_ = cv::Mat();
  auto_before_offset_.reset();
  derived_f_ = derived_b_ = derived_att_ = cv::Mat();
  view_->clearPhoto();
  view_->setMarks(marks_);
  overlay_->setText(tr("Choose an exemplar on the left."));
  result_->clear();
  fillTree();
  filterTree(filter_->text());
  startThumbnails();
  LibraryView::addRecent(file);
  library_view_->setLibrary(file);
  library_view_->refreshRecent();
  import_view_->setLibrary(file);
  capture_view_->setLibrary(file);
  split_view_->setLibrary(file);
  calibrate_view_->setLibrary(file);
  batch_view_->setLibrary(file);
  capture_view_->setCalibration(std::nullopt);
  if (currentView() == View::Library) {
    // Straight to the work: its exemplars when it has some, else getting photos in.
    int exemplars = 0;
    for (int i = 0; i < tree_->topLevelItemCount(); ++i) exemplars += tree_->topLevelItem(i)->childCount();
    if (exemplars > 0) showView(View::Annotate);
    else if (tree_->topLevelItemCount() > 0) showView(View::Import);
  }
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
  QString tip = q(db::toString(e.state));
  QBrush colour;
  if (e.state == db::ExemplarState::Failed) {
    tip = tr("failed: %1").arg(q(e.failure_reason));
    colour = QBrush(QColor(180, 0, 0));
  } else if (e.state == db::ExemplarState::Suspect) {
    tip = tr("suspect: %1 (not painted with until accepted)").arg(q(e.suspect_reason));
    colour = QBrush(QColor(190, 110, 0));
  } else if (e.state == db::ExemplarState::Extracted && e.accepted) {
    tip = tr("extracted (suspect, accepted: %1)").arg(q(e.suspect_reason));
  }
  for (int c = 0; c < 3; ++c) {
    it->setToolTip(c, tip);
    it->setForeground(c, colour);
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
    // Cancelled: the tree shows the exemplar still being edited. Also once the event that
    // moved it is done: a click selects its item after this (the current item changes on
    // the press, the selection follows it).
    if (!current_) {
      reverting_selection_ = true;
      tree_->setCurrentItem(before);
      reverting_selection_ = false;
      return;
    }
    const auto revert = [this, id = current_->id] {
      QTreeWidgetItem* keep = itemFor(id);
      if (!keep || !current_ || current_->id != id) return;
      reverting_selection_ = true;
      tree_->setCurrentItem(keep);
      tree_->clearSelection();
      keep->setSelected(true);
      reverting_selection_ = false;
    };
    revert();
    QTimer::singleShot(0, this, revert);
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
  derived_f_ = derived_b_ = derived_att_ = cv::Mat();
  lightness_ = cv::Mat();
  setMaskLayer(current_->role == db::Role::Shape ? MaskLayer::Shape : MaskLayer::Foreground);
  overlay_->setText(current_->state == db::ExemplarState::Failed
                        ? tr("Extraction failed: %1").arg(q(current_->failure_reason))
                        : current_->state == db::ExemplarState::Extracted ? tr("Loading the overlay...")
                                                                          : tr("Not extracted yet."));
  showStateResult();
  {
    reverting_selection_ = true;
    tree_->setCurrentItem(itemFor(id));
    reverting_selection_ = false;
  }
  showView(View::Annotate);
  startPrepare(current_->state == db::ExemplarState::Extracted);
  updateControls();
  updateTitle();
  return true;
}

void StudioWindow::showStateResult() {
  QString t;
  if (current_ && current_->state == db::ExemplarState::Failed) t = tr("Failed: %1").arg(q(current_->failure_reason));
  else if (current_ && current_->state == db::ExemplarState::Suspect)
    t = tr("Suspect: %1. Not painted with until accepted; or correct the marks and Extract again.")
            .arg(q(current_->suspect_reason));
  result_->setText(t);
  result_->setStyleSheet(current_ && current_->state == db::ExemplarState::Suspect ? QStringLiteral("color: #a05a00")
                                                                                  : QStringLiteral("color: #b00000"));
}

bool StudioWindow::acceptSuspect() {
  if (!current_ || !lib_ || extracting_ || current_->state != db::ExemplarState::Suspect) return false;
  try {
    lib_->acceptExemplar(current_->id);
    current_ = lib_->exemplar(current_->id);
  } catch (const std::exception& e) {
    say(tr("Not accepted: %1").arg(q(e.what())), true);
    return false;
  }
  updateTreeItem(*current_);
  showStateResult();
  say(tr("Accepted %1: it is painted with (suspect: %2).").arg(q(current_->name), q(current_->suspect_reason)));
  updateControls();
  return true;
}

void StudioWindow::startThumbnails() {
  if (!lib_) return;
  auto in = std::make_shared<Thumbnails>();
  in->generation = generation_;
  const fs::path file = lib_->file();
  if (!thumbs_watch_) {
    thumbs_watch_ = new QFutureWatcher<std::shared_ptr<Thumbnails>>(this);
    connect(thumbs_watch_, &QFutureWatcherBase::finished, this, &StudioWindow::onThumbnails);
  }
  thumbs_watch_->setFuture(QtConcurrent::run(&pool_, [in, file] {
    try {
      const db::Library lib = db::Library::open(file, db::OpenMode::ReadOnly);
      for (const auto& m : lib.media()) {
        std::map<std::int64_t, std::vector<db::Exemplar>> by_capture;
        for (auto& e : lib.exemplars(m.id)) by_capture[e.capture_id].push_back(std::move(e));
        for (const auto& [cid, list] : by_capture) {
          cv::Mat photo;
          try {
            photo = toBgr8(lib.decodeCapture(cid));
          } catch (const std::exception&) {
            continue;  // RAW or unreadable: no thumbnail (choosing it says why)
          }
          for (const auto& e : list) {
            const cv::Rect r = e.annotation.region.empty() ? cv::Rect(0, 0, photo.cols, photo.rows)
                                                           : e.annotation.region & cv::Rect(0, 0, photo.cols, photo.rows);
            if (r.width < 2 || r.height < 2) continue;
            const double f = std::min(double(kThumbWidth) / r.width, double(kThumbHeight) / r.height);
            cv::Mat small;
            cv::resize(photo(r), small, cv::Size(std::max(1, int(r.width * f)), std::max(1, int(r.height * f))), 0, 0,
                       cv::INTER_AREA);
            in->images.emplace_back(e.id, toImage(small));
          }
        }
      }
    } catch (const std::exception&) {
      // No thumbnails: the tree works without them.
    }
    return in;
  }));
}

void StudioWindow::onThumbnails() {
  const std::shared_ptr<Thumbnails> r = thumbs_watch_->result();
  if (!r) return;
  for (const auto& [id, img] : r->images)
    if (QTreeWidgetItem* it = itemFor(id)) it->setIcon(0, QIcon(QPixmap::fromImage(img)));
}

void StudioWindow::startPrepare(bool with_overlay) {
  auto in = std::make_shared<Prepared>();
  in->generation = ++generation_;
  in->capture_id = current_->capture_id;
  in->region = marks_.region;
  if (photo_capture_ == current_->capture_id) in->photo = photo_;
  in->role = current_->role;
  if (current_->role != db::Role::Shape) in->before_id = current_->annotation.before_capture_id;
  if (in->before_id && *in->before_id == before_capture_) in->before = before_photo_;
  const bool derived = with_overlay && current_->role != db::Role::Shape;
  const fs::path file = lib_->file();
  const std::int64_t ex_id = current_->id;
  loading_ = true;
  updateControls();
  if (!prepare_watch_) {
    prepare_watch_ = new QFutureWatcher<std::shared_ptr<Prepared>>(this);
    connect(prepare_watch_, &QFutureWatcherBase::finished, this, &StudioWindow::onPrepared);
  }
  prepare_watch_->setFuture(QtConcurrent::run(&pool_, [in, file, ex_id, with_overlay, derived] {
    try {
      // Its own read-only connection: a Library is used by one thread at a time.
      std::optional<db::Library> lib;
      const bool need_before = in->before_id && in->before.empty();
      if (in->photo.empty() || with_overlay || need_before) lib.emplace(db::Library::open(file, db::OpenMode::ReadOnly));
      if (in->photo.empty()) in->photo = toBgr8(lib->decodeCapture(in->capture_id));
      if (need_before) in->before = toBgr8(lib->decodeCapture(*in->before_id));
      if (derived) in->derived = derivedMasks(*lib, ex_id, in->role);
      in->region &= cv::Rect(0, 0, in->photo.cols, in->photo.rows);
      if (!in->before.empty() && in->region.width >= 8 && in->region.height >= 8) {
        // What extraction does without a manual alignment, shown as the offset at the
        // region's centre (the view shifts the before photo; a drag corrects from there).
        try {
          if (const auto h = annotate::registerBeforePhoto(in->photo, in->before, in->region)) {
            // The before px shown at the region's centre c: H maps it onto c.
            const std::vector<cv::Point2d> c{{in->region.x + in->region.width / 2.0, in->region.y + in->region.height / 2.0}};
            std::array<double, 9> hv = *h;
            std::vector<cv::Point2d> b;
            cv::perspectiveTransform(c, b, cv::Mat(3, 3, CV_64F, hv.data()).inv());
            in->auto_before_offset = cv::Point2f(c[0] - b[0]);
          }
        } catch (const std::exception&) {
          // No automatic registration to show; extraction will say why if it needs one.
        }
      }
      if (in->region.width >= 8 && in->region.height >= 8) {
        in->lightness = smoothedLightness(in->photo, in->region, &in->auto_threshold);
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
  auto_before_offset_ = r->auto_before_offset;
  if (r->before_id && !r->before.empty()) {
    before_capture_ = *r->before_id;
    before_photo_ = r->before;
    const cv::Rect area = displayArea(marks_.region, photo_.size()) & cv::Rect(0, 0, before_photo_.cols, before_photo_.rows);
    if (!area.empty()) view_->setBefore(before_photo_(area), area.tl());
  } else if (!r->before_id) {
    view_->clearBefore();
  }
  if (!r->derived.f.empty() || !r->derived.b.empty()) {
    derived_region_ = current_->annotation.region & cv::Rect(0, 0, photo_.cols, photo_.rows);
    derived_f_ = r->derived.f;
    derived_b_ = r->derived.b;
    derived_att_ = r->derived.att;
  }
  if (!r->overlay.empty()) overlay_->setImage(toImage(r->overlay));
  if (!r->error.isEmpty()) say(tr("%1: %2").arg(q(current_->name), r->error), true);
  else say(tr("%1 (%2, %3)").arg(q(current_->name), q(db::toString(current_->role)), q(db::toString(current_->state))));
  refreshMask();
  updateControls();
  emit exemplarReady();
}

cv::Mat StudioWindow::layerMask(MaskLayer l) const {
  if (!current_) return {};
  const cv::Mat& over = marks_.maskOf(l);
  if (!over.empty()) return over;
  const cv::Rect& region = marks_.region;
  if (lightness_.empty() || lightness_region_ != (region & cv::Rect(0, 0, photo_.cols, photo_.rows))) return {};
  switch (l) {
    case MaskLayer::Shape:
      return refitMask(shapePreview(thresholdMask(lightness_, threshold()), nullptr), lightness_region_, region);
    case MaskLayer::Foreground:
    case MaskLayer::Background: {
      const cv::Mat& d = l == MaskLayer::Foreground ? derived_f_ : derived_b_;
      if (!d.empty() && d.size() == derived_region_.size()) return refitMask(d, derived_region_, region);
      // Not extracted: the thresholded paint the spine runs through (both strokes where they touch).
      runtime::Polyline local = marks_.of(l == MaskLayer::Foreground ? SpineTarget::Foreground : SpineTarget::Background);
      for (auto& p : local) p -= cv::Point2f(lightness_region_.tl());
      return refitMask(strokeUnder(thresholdMask(lightness_, threshold()), local), lightness_region_, region);
    }
    case MaskLayer::Attenuation:
      if (!derived_att_.empty() && derived_att_.size() == derived_region_.size())
        return refitMask(derived_att_, derived_region_, region);
      return cv::Mat::zeros(region.size(), CV_8UC1);
  }
  return {};
}

cv::Mat StudioWindow::shapePreview(const cv::Mat& paint, QString* problem) const {
  // What extraction will keep of the threshold mask (the stroke under the spine, specks
  // dropped, close pieces joined), so the mask shown is the mask extracted. Where extraction
  // would refuse it, the raw threshold mask and the reason.
  runtime::Polyline local = marks_.spine;
  for (auto& p : local) p -= cv::Point2f(lightness_region_.tl());
  try {
    return annotate::strokeMask(paint, local);
  } catch (const annotate::ExtractError& e) {
    if (problem) *problem = QString::fromStdString(e.what());
    return paint;
  }
}

void StudioWindow::refreshMask() {
  const bool ready = !lightness_.empty() && lightness_region_ == (marks_.region & cv::Rect(0, 0, photo_.cols, photo_.rows));
  const bool pair = current_ && current_->role != db::Role::Shape;
  const bool brushing = view_->tool() == MarkTool::Brush;
  const cv::Point at = marks_.region.tl();
  std::vector<Tint> tints;
  cv::Mat cyan;
  cv::Mat shape_preview;  // a shape's mask as shown, also the brush's start (computed once)
  if (!current_ || !ready) {
    view_->setMask(cv::Mat(), {0, 0});
  } else if (!pair) {
    // A shape's override replaces the threshold mask entirely (extraction ignores the threshold).
    shape_mask_problem_.clear();
    if (!marks_.mask.empty()) view_->setMask(marks_.mask, at);
    else {
      shape_preview = shapePreview(thresholdMask(lightness_, threshold()), &shape_mask_problem_);
      view_->setMask(shape_preview, lightness_region_.tl());
    }
  } else {
    // F and B as far as known: painted, else extracted, else (being painted) the start.
    for (MaskLayer l : {MaskLayer::Background, MaskLayer::Foreground}) {
      const bool known = !marks_.maskOf(l).empty() ||
                         !(l == MaskLayer::Foreground ? derived_f_ : derived_b_).empty() ||
                         (brushing && mask_layer_ == l);
      if (known) tints.push_back({layerMask(l), at, tintOf(l), false});
    }
    if (brushing && mask_layer_ == MaskLayer::Attenuation)
      tints.push_back({layerMask(MaskLayer::Attenuation), at, kAttenuationTint, true});
    // The threshold mask only while no F/B is known: it would hide them.
    if (tints.empty()) view_->setMask(thresholdMask(lightness_, threshold()), lightness_region_.tl());
    else view_->setMask(cv::Mat(), {0, 0});
  }
  view_->setTints(std::move(tints));
  if (ready) {
    const cv::Mat brush = mask_layer_ == MaskLayer::Shape && !shape_preview.empty()
                              ? refitMask(shape_preview, lightness_region_, marks_.region)
                              : layerMask(mask_layer_);
    view_->setBrushMask(brush, at, tintOf(mask_layer_), mask_layer_ == MaskLayer::Attenuation);
  } else {
    view_->setBrushMask(cv::Mat(), at, tintOf(mask_layer_), false);
  }
  view_->setBeforeOffset(beforeOffset());
}

cv::Point2f StudioWindow::beforeOffset() const {
  if (marks_.before_alignment) return translationOf(*marks_.before_alignment);
  return auto_before_offset_.value_or(cv::Point2f(0, 0));
}

void StudioWindow::onMaskPainted(const cv::Mat& mask, bool erased) {
  if (!current_ || mask.size() != marks_.region.size()) return;
  Marks m = marks_;
  m.maskOf(mask_layer_) = mask;
  editMarks(m, erased ? tr("Erase mask") : tr("Paint mask"));
}

void StudioWindow::onBeforeMoved(cv::Point2f offset, bool nudged) {
  if (!current_ || current_->role == db::Role::Shape) return;
  Marks m = marks_;
  m.before_alignment = translationHomography(offset);
  editMarks(m, nudged ? tr("Nudge before photo") : tr("Move before photo"), nudged ? kNudgeCommand : -1);
}

void StudioWindow::setMaskLayer(MaskLayer l) {
  const db::Role role = current_ ? current_->role : db::Role::Shape;
  if (role == db::Role::Shape) l = MaskLayer::Shape;
  else if (l == MaskLayer::Shape || (l == MaskLayer::Attenuation && role != db::Role::Smudge)) l = MaskLayer::Foreground;
  mask_layer_ = l;
  const int i = layer_combo_->findData(int(l));
  if (i >= 0) {
    const QSignalBlocker b(layer_combo_);
    layer_combo_->setCurrentIndex(i);
  }
  refreshMask();
  updateControls();
}

void StudioWindow::setBrushErase(bool erase) {
  view_->setBrushErase(erase);
  const QSignalBlocker b1(paint_button_), b2(erase_button_);
  paint_button_->setChecked(!erase);
  erase_button_->setChecked(erase);
  view_->update();
}

void StudioWindow::setBrushRadius(double r) {
  view_->setBrushRadius(r);
  const QSignalBlocker b(radius_box_);
  radius_box_->setValue(static_cast<int>(std::lround(view_->brushRadius())));
}

void StudioWindow::clearMaskOverride() {
  if (marks_.maskOf(mask_layer_).empty()) return;
  Marks m = marks_;
  m.maskOf(mask_layer_) = cv::Mat();
  editMarks(m, tr("Clear mask override"));
}

void StudioWindow::resetBeforeAlignment() {
  if (!marks_.before_alignment) return;
  Marks m = marks_;
  m.before_alignment.reset();
  editMarks(m, tr("Reset before alignment"));
}

double StudioWindow::threshold() const { return marks_.mask_threshold.value_or(auto_threshold_); }

double StudioWindow::defaultFootprintDensity() { return annotate::ExtractParams{}.footprint_density; }

double StudioWindow::footprintDensity() const { return marks_.footprint_density.value_or(defaultFootprintDensity()); }

int StudioWindow::footprintSliderValue(double d) {
  d = std::clamp(d, kFootprintMin, kFootprintMax);
  return static_cast<int>(std::lround(kFootprintSteps * std::log(d / kFootprintMin) / std::log(kFootprintMax / kFootprintMin)));
}

double StudioWindow::footprintOfSlider(int v) {
  const double d = kFootprintMin * std::pow(kFootprintMax / kFootprintMin, double(v) / kFootprintSteps);
  return std::clamp(std::round(d * 1000) / 1000, kFootprintMin, kFootprintMax);  // the spin box's 0.001
}

QString StudioWindow::footprintText() const { return footprint_label_->text(); }

QString StudioWindow::thresholdText() const { return threshold_label_->text(); }

bool StudioWindow::dirty() const { return current_ && !undo_->isClean(); }

const QImage& StudioWindow::overlay() const { return overlay_->image(); }

QString StudioWindow::resultText() const { return result_->text(); }

void StudioWindow::editMarks(const Marks& m, const QString& what, int merge_id) {
  if (!current_ || extracting_ || m == marks_) return;
  Marks same_threshold = m;
  same_threshold.mask_threshold = marks_.mask_threshold;
  const bool threshold_only = same_threshold == marks_;
  undo_->push(new MarksCommand(this, marks_, m, what, merge_id >= 0 ? merge_id : threshold_only ? kThresholdCommand : -1));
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
  brush_action_->setChecked(t == MarkTool::Brush);
  align_action_->setChecked(t == MarkTool::AlignBefore);
  if (t == MarkTool::AlignBefore) view_->setFocus();  // the arrow keys nudge
  refreshMask();  // a pair's layer being painted is shown while the brush is up
}

void StudioWindow::setThreshold(std::optional<double> l_star) {
  Marks m = marks_;
  if (l_star) l_star = std::clamp(*l_star, 0.0, 100.0);
  m.mask_threshold = l_star;
  editMarks(m, l_star ? tr("Set threshold") : tr("Automatic threshold"));
}

void StudioWindow::setFootprintDensity(std::optional<double> d) {
  if (!current_ || current_->role != db::Role::Smudge) return;
  Marks m = marks_;
  if (d) d = std::clamp(*d, kFootprintMin, kFootprintMax);
  m.footprint_density = d;
  // A drag merges into one step; going back to automatic is a step of its own, so undo after
  // it restores the value that was set.
  if (d) editMarks(m, tr("Set footprint density"), kFootprintCommand);
  else editMarks(m, tr("Automatic footprint density"));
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
  derived_f_ = derived_b_ = derived_att_ = cv::Mat();
  refreshMask();
  current_->state = db::ExemplarState::Annotated;
  current_->failure_reason.clear();
  current_->suspect_reason.clear();
  current_->accepted = false;
  if (was_derived) overlay_->setText(tr("The marks changed: the library dropped the earlier extraction. Extract to derive from these marks."));
  showStateResult();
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
  const db::Role role = current_->role;
  // An extraction that exists is kept when the new one fails (the library is left as it was).
  const bool had_good = current_->state == db::ExemplarState::Extracted || current_->state == db::ExemplarState::Suspect;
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
  extract_watch_->setFuture(QtConcurrent::run(&pool_, [file, id, a, filter, role, had_good] {
    auto r = std::make_shared<Extracted>();
    const auto t0 = std::chrono::steady_clock::now();
    try {
      db::Library lib = db::Library::open(file);
      // The marks and what is derived from them commit together: the CLI's code path
      // (extractLibrary marks the exemplar failed with the reason, as rb-annotate does).
      struct KeepGood {};
      try {
        lib.transaction([&] {
          lib.updateAnnotation(id, a);
          const auto report = annotate::extractLibrary(lib, filter);
          for (const auto& o : report.outcomes)
            if (o.id == id) r->outcome = o;
          if (had_good && !r->outcome.extracted) throw KeepGood{};  // rolls back: marks and derived as they were
        });
      } catch (const KeepGood&) {
        r->kept_good = true;
      }
      if (r->outcome.extracted) {
        r->overlay = annotate::renderOverlay(lib, id);
        r->derived = derivedMasks(lib, id, role);
      }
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
    ok = r->outcome.extracted;
    if (r->kept_good) {
      // Nothing was written: the marks stay unsaved, the good extraction stays shown.
      result_->setText(tr("Failed: %1\nThe last good extraction is kept (with the marks it came from); these marks "
                          "are not saved. Correct them and Extract again, or Save marks to store them (which drops "
                          "the extraction).")
                           .arg(q(r->outcome.reason)));
      result_->setStyleSheet(QStringLiteral("color: #b00000"));
      say(tr("%1: extraction failed, the last good one is kept: %2").arg(q(current_->name), q(r->outcome.reason)), true);
      updateTreeItem(*current_);
      updateControls();
      updateTitle();
      emit extractionFinished(false);
      return;
    }
    undo_->setClean();  // the marks are in the library now
    updateTreeItem(*current_);
    derived_region_ = current_->annotation.region & cv::Rect(0, 0, photo_.cols, photo_.rows);
    derived_f_ = r->derived.f;
    derived_b_ = r->derived.b;
    derived_att_ = r->derived.att;
    refreshMask();
    if (ok) {
      overlay_->setImage(toImage(r->overlay));
      showStateResult();
      say(tr("Extracted %1 in %2 s.").arg(q(current_->name)).arg(r->seconds, 0, 'f', 2));
    } else {
      overlay_->setText(tr("Extraction failed: %1").arg(q(r->outcome.reason)));
      result_->setText(tr("Failed: %1").arg(q(r->outcome.reason)));
      say(tr("%1: extraction failed: %2").arg(q(current_->name), q(r->outcome.reason)), true);
    }
  }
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
  const bool smudge = have && current_->role == db::Role::Smudge;
  footprint_group_->setVisible(smudge);
  footprint_group_->setEnabled(idle && smudge);
  {
    const QSignalBlocker b1(footprint_slider_), b2(footprint_spin_), b3(footprint_auto_box_);
    footprint_slider_->setValue(footprintSliderValue(footprintDensity()));
    footprint_spin_->setValue(footprintDensity());
    footprint_auto_box_->setChecked(!marks_.footprint_density.has_value());
  }
  if (smudge) {
    const double def = defaultFootprintDensity();
    QString t = marks_.footprint_density
                    ? tr("Trail: where the finger laid more than %1 of B's full density (set; default %2).")
                          .arg(footprintDensity(), 0, 'f', 3).arg(def, 0, 'f', 2)
                    : tr("Trail: where the finger laid more than %1 of B's full density (automatic).").arg(def, 0, 'f', 2);
    if (!marks_.foreground_mask.empty()) {
      t += tr("\nNot used: the painted F overrides it.");
    } else if (!derived_f_.empty() && current_->state == db::ExemplarState::Extracted) {
      // The F shown is what the last extraction derived, with the library's value.
      const double shown = current_->annotation.footprint_density.value_or(def);
      if (std::abs(shown - footprintDensity()) > 1e-9)
        t += tr("\nThe F shown was extracted at %1: Extract to see this value's trail.").arg(shown, 0, 'f', 3);
    }
    footprint_label_->setText(t);
  } else {
    footprint_label_->clear();
  }
  if (auto* model = qobject_cast<QStandardItemModel*>(layer_combo_->model())) {
    model->item(0)->setEnabled(!pair);
    model->item(1)->setEnabled(pair);
    model->item(2)->setEnabled(pair);
    model->item(3)->setEnabled(smudge);
  }
  layer_combo_->setEnabled(idle);
  paint_button_->setEnabled(idle);
  erase_button_->setEnabled(idle);
  level_box_->setEnabled(idle && mask_layer_ == MaskLayer::Attenuation);
  const bool overridden = have && !marks_.maskOf(mask_layer_).empty();
  clear_override_button_->setEnabled(idle && overridden);
  override_label_->setText(!have ? QString()
                           : overridden ? tr("%1: painted").arg(layer_combo_->currentText())
                                        : tr("%1: automatic").arg(layer_combo_->currentText()));
  override_label_->setToolTip(overridden ? tr("Extraction uses the painted mask; Clear override goes back to automatic")
                                         : tr("Extraction computes this mask; painting starts from the one shown"));
  const bool before = pair && current_->annotation.before_capture_id.has_value();
  before_group_->setEnabled(idle && before);
  before_group_->setVisible(!have || pair);
  before_reset_button_->setEnabled(idle && marks_.before_alignment.has_value());
  if (!before) {
    before_label_->setText(pair ? tr("No before photo for this pair.") : QString());
  } else if (marks_.before_alignment) {
    const cv::Point2f d = beforeOffset();
    before_label_->setText(tr("offset %1, %2 px (manual)").arg(d.x, 0, 'f', 1).arg(d.y, 0, 'f', 1));
  } else {
    before_label_->setText(auto_before_offset_
                               ? tr("offset %1, %2 px (automatic: ORB registration, as extraction does; drag to correct)")
                                     .arg(auto_before_offset_->x, 0, 'f', 1)
                                     .arg(auto_before_offset_->y, 0, 'f', 1)
                               : tr("automatic registration found too few matching features: align by hand"));
  }
  extract_button_->setEnabled(idle && !loading_);
  extract_action_->setEnabled(idle && !loading_);
  save_button_->setEnabled(idle && dirty());
  save_action_->setEnabled(idle && dirty());
  tree_->setEnabled(!extracting_);
  accept_button_->setVisible(have && current_->state == db::ExemplarState::Suspect);
  accept_button_->setEnabled(idle);
  busy_->setVisible(extracting_ || loading_);
  {
    const QSignalBlocker b1(threshold_slider_), b2(auto_box_);
    threshold_slider_->setValue(static_cast<int>(std::lround(threshold() * kSliderSteps)));
    auto_box_->setChecked(!marks_.mask_threshold.has_value());
  }
  threshold_label_->setText(have ? (marks_.mask_threshold ? tr("L* %1 (set; automatic %2)")
                                                                   .arg(threshold(), 0, 'f', 1)
                                                                   .arg(auto_threshold_, 0, 'f', 1)
                                                             : tr("L* %1 (automatic)").arg(threshold(), 0, 'f', 1)) +
                                       (!pair && !marks_.mask.empty() ? tr("\nnot used: the painted mask overrides it") : QString()) +
                                       (!pair && marks_.mask.empty() && !shape_mask_problem_.isEmpty()
                                            ? tr("\nextraction would refuse this mask: %1").arg(shape_mask_problem_)
                                            : QString())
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
