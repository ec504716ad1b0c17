// rb-annotate-studio's window: a library's media and exemplars on the left, the chosen
// exemplar's photo with its marks in the centre (overlay of what extraction derived below
// it), marks, threshold, Extract and Save on the right. Marks edits are undoable; nothing
// is written to the library until Save or Extract. Every public slot is what a control or
// menu does, so the tests drive the real paths.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include <QFutureWatcher>
#include <QImage>
#include <QMainWindow>
#include <QString>
#include <QThreadPool>

#include "realbrush/db/library.hpp"
#include "realbrush/studio/mark_view.hpp"
#include "realbrush/studio/marks.hpp"

class QAction;
class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QGroupBox;
class QSpinBox;
class QLabel;
class QLineEdit;
class QMenu;
class QToolBar;
class QActionGroup;
class QProgressBar;
class QPushButton;
class QRadioButton;
class QSlider;
class QTabWidget;
class QTreeWidget;
class QTreeWidgetItem;
class QUndoStack;

namespace realbrush::studio {

class OverlayView;
class LibraryView;
class ImportView;
class CaptureView;
class SplitView;
class CalibrateView;
class BatchView;
struct Prepared;
struct Extracted;
struct Thumbnails;

class StudioWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit StudioWindow(QWidget* parent = nullptr);
  ~StudioWindow() override;

  /// The studio's views, as tabs: Library, Import, Capture, Split, Annotate.
  enum class View { Library, Import, Capture, Calibrate, Split, Batch, Annotate };
  void showView(View v);
  View currentView() const;
  QTabWidget* views() const { return views_; }
  LibraryView* libraryView() const { return library_view_; }
  ImportView* importView() const { return import_view_; }
  CaptureView* captureView() const { return capture_view_; }
  SplitView* splitView() const { return split_view_; }
  CalibrateView* calibrateView() const { return calibrate_view_; }
  BatchView* batchView() const { return batch_view_; }

  /// Creates a new, empty library file and opens it. False with the reason said when the
  /// file exists or cannot be created.
  bool newLibrary(const QString& file);
  /// Adds a medium to the open library (db::nameProblem checks the name); its id, or
  /// nullopt with the reason said.
  std::optional<std::int64_t> addMedium(const QString& name, const QString& description = {});
  /// Re-reads the library's media and exemplars into every view (after an import or capture).
  void refreshLibrary();

  /// Opens a library file (asking first about unsaved marks). False with a message box
  /// and the status bar saying why when it cannot be opened.
  bool openLibrary(const QString& file);
  QString libraryFile() const;
  /// Shows an exemplar (asking first about unsaved marks). False when the user cancelled
  /// or there is no such exemplar. Its photo and overlay load on a worker: exemplarReady().
  bool selectExemplar(std::int64_t id);
  std::optional<std::int64_t> findExemplar(const QString& medium, const QString& name) const;
  /// The exemplar shown, as last read from the library (state, failure reason).
  const std::optional<db::Exemplar>& current() const { return current_; }

  const Marks& marks() const { return marks_; }
  /// Replaces the marks as one undo step named `what`. Consecutive edits with the same
  /// merge_id >= 0 are one step (threshold moves always merge).
  void editMarks(const Marks& m, const QString& what, int merge_id = -1);
  bool dirty() const;
  bool loading() const { return loading_; }
  bool extracting() const { return extracting_; }
  /// Lightness threshold in use (the override or the automatic one).
  double threshold() const;
  double autoThreshold() const { return auto_threshold_; }
  /// A smudge's footprint density in use: the marks' value, else extraction's default
  /// (annotate::ExtractParams{}.footprint_density).
  double footprintDensity() const;
  static double defaultFootprintDensity();
  /// Time the last extraction took in the worker (save + extract + overlay), s.
  double lastExtractSeconds() const { return last_extract_s_; }
  const QImage& overlay() const;
  const QString& lastMessage() const { return last_message_; }
  /// The message under the Extract button: the failure reason after a failed extraction.
  QString resultText() const;

  MarkView* markView() const { return view_; }
  QSlider* thresholdSlider() const { return threshold_slider_; }
  QTreeWidget* exemplarTree() const { return tree_; }
  /// The tree's filter box: shows the exemplars whose name, role or state contains its text.
  QLineEdit* exemplarFilter() const { return filter_; }
  OverlayView* overlayView() const { return overlay_; }
  /// What Help > Keyboard shortcuts lists: every action with a shortcut, one a line.
  QString shortcutsText() const;
  QUndoStack* undoStack() const { return undo_; }
  MaskLayer maskLayer() const { return mask_layer_; }
  /// The mask the brush starts from for `l` (region-sized): the override when set, else the
  /// automatic result (threshold mask, extracted F/B, or for an unextracted pair the
  /// thresholded paint under that spine; attenuation: as extracted, else 0). Empty while
  /// the region's lightness is not ready.
  cv::Mat layerMask(MaskLayer l) const;
  /// The before photo's offset in use (translation part of before_alignment; 0 when automatic).
  cv::Point2f beforeOffset() const;
  QSpinBox* brushRadiusBox() const { return radius_box_; }
  /// The "Footprint (trail end)" controls: shown and enabled for smudge pairs only.
  QGroupBox* footprintGroup() const { return footprint_group_; }
  QCheckBox* footprintAutoBox() const { return footprint_auto_box_; }
  /// Log scale over 0.01..0.5 (footprintSliderValue / footprintOfSlider convert).
  QSlider* footprintSlider() const { return footprint_slider_; }
  QDoubleSpinBox* footprintSpinBox() const { return footprint_spin_; }
  QString footprintText() const;
  /// The mask panel's text (threshold, and why extraction would refuse the mask, if it would).
  QString thresholdText() const;
  static int footprintSliderValue(double density);
  static double footprintOfSlider(int value);

 public slots:
  bool save();
  /// Saves the marks and extracts this exemplar on a worker (extractionFinished()).
  void extract();
  void suggestSpine();
  void reverseSpine();
  void setTarget(realbrush::studio::SpineTarget t);
  /// nullopt: automatic.
  void setThreshold(std::optional<double> l_star);
  /// A smudge's trail end (Annotation::footprint_density), clamped to 0.01..0.5; nullopt:
  /// extraction's default. Consecutive values merge into one undo step; automatic does not.
  void setFootprintDensity(std::optional<double> density);
  void setTool(realbrush::studio::MarkTool t);
  /// Which mask override the brush edits (layers the role lacks fall back to its first).
  void setMaskLayer(realbrush::studio::MaskLayer l);
  void setBrushErase(bool erase);
  void setBrushRadius(double capture_px);
  /// Drops the active layer's override: extraction goes back to its automatic mask.
  void clearMaskOverride();
  /// Drops the manual alignment: extraction registers the before photo itself (ORB).
  void resetBeforeAlignment();
  /// A suspect exemplar (quality figures over a limit) accepted for painting.
  bool acceptSuspect();
  /// Shows the exemplars matching `text` (name, role or state; case-insensitive).
  void filterTree(const QString& text);

 signals:
  /// The exemplar's photo, threshold mask and (when extracted) overlay are shown.
  void exemplarReady();
  void extractionFinished(bool ok);

 protected:
  void closeEvent(QCloseEvent* e) override;
  /// The tree takes plain letters (keyboard search) before the tools' one-letter shortcuts.
  bool eventFilter(QObject* watched, QEvent* e) override;

 private:
  friend class MarksCommand;
  void buildUi();
  void openLibraryDialog();
  void newLibraryDialog();
  void newMediumDialog();
  void fillRecentMenu();
  void onViewChanged();
  void fillTree();
  void updateTreeItem(const db::Exemplar& e);
  QTreeWidgetItem* itemFor(std::int64_t id) const;
  void onTreeSelection(QTreeWidgetItem* now, QTreeWidgetItem* before);
  /// true when it is fine to drop the current marks (saved, discarded, or none changed).
  bool confirmLeave(const QString& doing);
  void applyMarks(const Marks& m);  // from undo/redo: shows them, recomputes what depends
  void startPrepare(bool with_overlay);
  void onPrepared();
  void onExtracted();
  void startThumbnails();
  void onThumbnails();
  void showShortcuts();
  /// The result line under Extract for the current exemplar's stored state.
  void showStateResult();
  void refreshMask();
  /// A shape's mask as extraction will keep it of the threshold mask `paint` (lightness
  /// region px); where extraction would refuse it, `paint` and the reason in *problem.
  cv::Mat shapePreview(const cv::Mat& paint, QString* problem) const;
  void onMaskPainted(const cv::Mat& mask, bool erased);
  void onBeforeMoved(cv::Point2f offset, bool nudged);
  void updateControls();
  void updateTitle();
  void say(const QString& text, bool error = false);

  std::optional<db::Library> lib_;
  std::optional<db::Exemplar> current_;
  Marks marks_;
  QUndoStack* undo_ = nullptr;

  // What the worker prepared for the current exemplar.
  std::int64_t photo_capture_ = -1;
  cv::Mat photo_;           // whole decoded capture, BGR (shared with workers, read-only)
  cv::Rect lightness_region_;
  cv::Mat lightness_;       // smoothed L* of lightness_region_
  double auto_threshold_ = 50;
  QString shape_mask_problem_;  ///< why extraction would refuse the shape's threshold mask, if it would
  std::int64_t before_capture_ = -1;
  cv::Mat before_photo_;    // whole decoded "before" capture, BGR
  std::optional<cv::Point2f> auto_before_offset_;  // the automatic registration, when it found one
  // What the last extraction derived for a pair (crop frame = derived_region_), the
  // brush's start for F, B and the attenuation mask. Dropped when the library drops it.
  cv::Rect derived_region_;
  cv::Mat derived_f_, derived_b_, derived_att_;
  MaskLayer mask_layer_ = MaskLayer::Shape;
  std::uint64_t generation_ = 0;
  bool loading_ = false, extracting_ = false;
  double last_extract_s_ = 0;
  QString last_message_;

  QThreadPool pool_;
  QFutureWatcher<std::shared_ptr<Prepared>>* prepare_watch_ = nullptr;
  QFutureWatcher<std::shared_ptr<Extracted>>* extract_watch_ = nullptr;
  QFutureWatcher<std::shared_ptr<Thumbnails>>* thumbs_watch_ = nullptr;

  QTabWidget* views_ = nullptr;
  LibraryView* library_view_ = nullptr;
  ImportView* import_view_ = nullptr;
  CaptureView* capture_view_ = nullptr;
  SplitView* split_view_ = nullptr;
  CalibrateView* calibrate_view_ = nullptr;
  BatchView* batch_view_ = nullptr;
  QMenu* recent_menu_ = nullptr;
  QToolBar* marks_bar_ = nullptr;
  QActionGroup* tool_group_ = nullptr;
  QTreeWidget* tree_ = nullptr;
  QLineEdit* filter_ = nullptr;
  QPushButton* accept_button_ = nullptr;
  QAction* shortcuts_action_ = nullptr;
  MarkView* view_ = nullptr;
  OverlayView* overlay_ = nullptr;
  QLabel* info_ = nullptr;
  QRadioButton* fg_button_ = nullptr;
  QRadioButton* bg_button_ = nullptr;
  QPushButton* reverse_button_ = nullptr;
  QPushButton* suggest_button_ = nullptr;
  QCheckBox* auto_box_ = nullptr;
  QSlider* threshold_slider_ = nullptr;
  QLabel* threshold_label_ = nullptr;
  QGroupBox* footprint_group_ = nullptr;
  QCheckBox* footprint_auto_box_ = nullptr;
  QSlider* footprint_slider_ = nullptr;
  QDoubleSpinBox* footprint_spin_ = nullptr;
  QLabel* footprint_label_ = nullptr;
  QCheckBox* mask_box_ = nullptr;
  QComboBox* layer_combo_ = nullptr;
  QRadioButton* paint_button_ = nullptr;
  QRadioButton* erase_button_ = nullptr;
  QSpinBox* radius_box_ = nullptr;
  QSpinBox* level_box_ = nullptr;
  QPushButton* clear_override_button_ = nullptr;
  QLabel* override_label_ = nullptr;
  QGroupBox* before_group_ = nullptr;
  QCheckBox* before_show_box_ = nullptr;
  QSlider* before_opacity_slider_ = nullptr;
  QCheckBox* before_diff_box_ = nullptr;
  QLabel* before_label_ = nullptr;
  QPushButton* before_reset_button_ = nullptr;
  QAction* brush_action_ = nullptr;
  QAction* align_action_ = nullptr;
  QPushButton* extract_button_ = nullptr;
  QPushButton* save_button_ = nullptr;
  QProgressBar* busy_ = nullptr;
  QLabel* result_ = nullptr;
  QAction* save_action_ = nullptr;
  QAction* extract_action_ = nullptr;
  QAction* draw_action_ = nullptr;
  QAction* move_action_ = nullptr;
  QAction* region_action_ = nullptr;
  bool reverting_selection_ = false;
};

}  // namespace realbrush::studio
