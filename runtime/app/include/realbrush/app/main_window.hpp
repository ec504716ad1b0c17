// rb-paint-app's window: a canvas to paint on with the media of one library, a paint tool
// (medium, colour, width, smear) and a finger (smudge), undo/redo, PNG and session saving.
// Every public slot is what a menu or control does, so tests drive the real paths.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <QColor>
#include <QFutureWatcher>
#include <QList>
#include <QMainWindow>
#include <QString>

#include "realbrush/app/autosave.hpp"
#include "realbrush/app/library_loader.hpp"
#include "realbrush/app/paint_session.hpp"

class QAction;
class QCheckBox;
class QCloseEvent;
class QDialog;
class QDockWidget;
class QDoubleSpinBox;
class QListWidget;
class QTimer;
class QToolButton;
class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QScrollArea;
class QSpinBox;

namespace realbrush::app {

class CanvasView;

/// Paint and Smudge draw strokes; Pick selects the stroke under a click (for Reroll, Repaint
/// and the panel of the exemplar pieces that made it).
enum class Tool { Paint, Smudge, Pick };

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(cv::Size canvas_size = {800, 600}, Background background = {}, QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Starts loading `file` on a worker thread (busy bar in the status bar); the current
  /// library stays in use until it has loaded. libraryLoaded() tells the outcome.
  void openLibrary(const QString& file);
  bool loading() const;
  /// Uses media already loaded (tests, embedders), synchronously.
  void setLibrary(LoadedLibrary library);
  const std::vector<MediumInfo>& media() const { return media_; }

  /// A new blank canvas (undoable history is dropped). Returns false with a message when
  /// the size or photo is refused.
  bool newCanvas(cv::Size size, const Background& background);

  void selectTool(Tool tool);
  Tool tool() const { return tool_; }
  bool setMedium(const QString& name);
  QString medium() const;
  void setColour(const QColor& c);
  QColor colour() const { return colour_; }
  void setBrushWidth(int px);
  int brushWidth() const;
  void setSmear(bool on);
  /// Pressure curve: the tablet's pressure p is used as p^gamma (1 linear; above 1 a light
  /// touch paints lighter, below 1 heavier). 0.25..4, remembered.
  void setPressureCurve(double gamma);
  double pressureCurve() const;
  /// Colours painted with lately, newest first (at most kRecentColours), remembered.
  static constexpr int kRecentColours = 8;
  const QList<QColor>& recentColours() const { return recent_colours_; }
  /// The eyedropper (Alt+click): the paint colour becomes the canvas colour at p (canvas px).
  void pickColourAt(const QPointF& p);

  // --- picking a stroke: reroll, repaint, its exemplars --------------------------------
  /// Selects the entry (-1: none) and shows its pieces in the Stroke panel.
  void selectStroke(int entry);
  int selectedStroke() const { return selected_; }
  /// The top-most stroke at canvas point p becomes the selection (Pick tool click).
  void pickStrokeAt(const QPointF& p);
  /// Re-synthesizes the selected stroke with a fresh seed (Ctrl+R); undoable.
  bool rerollSelected();
  /// Repaints with `medium` the selected stroke, or every paint stroke when none is selected
  /// or `all`; paths, colours, widths, seeds and order are kept. Undoable.
  bool repaintInMedium(const QString& medium, bool all = false);
  /// The Stroke panel's list of pieces (one row per trace segment, thumbnail as icon).
  QListWidget* piecesList() const { return pieces_; }

  // --- nothing lost ------------------------------------------------------------------------
  /// Autosaves into a folder of its own under `root` at most interval_ms after a change
  /// (the app: AppDataLocation/autosave, 10 s). Returns false with a message when the folder
  /// cannot be made.
  bool enableAutosave(const QString& root = Autosave::defaultRoot(), int interval_ms = 10000);
  Autosave* autosave() const { return autosave_.get(); }
  /// Writes the autosave now if the session changed since the last one.
  bool autosaveNow();
  /// On start: when a window under the autosave root died with an autosave, asks whether
  /// to recover the newest (dialog "recoverBox": Recover / Discard / Not now). Recovering
  /// shows its canvas at once and paints its script once a library is in (now when one is).
  /// Returns true when the user chose to recover.
  bool offerRecovery(const QString& root = Autosave::defaultRoot());
  /// The library the recovered session names (to open when none was given).
  const QString& recoveryLibrary() const { return recovery_library_; }
  /// With unsaved work, asks (dialog "unsavedBox": Save / Discard / Cancel) before `doing`
  /// ("closing", "opening another session", ...). True when the work is saved or may go.
  bool maybeKeepWork(const QString& doing);
  /// The session file Save writes to (empty until saved or opened).
  const QString& sessionFile() const { return session_file_; }
  /// Library opened last (QSettings), empty if none or gone.
  static QString lastLibrary();

  bool savePng(const QString& file);
  /// File > Export: by the extension, OpenRaster (.ora: every layer, stack.xml, the merged
  /// picture) or PNG with `bits` 8 or 16 a channel (the flattened picture).
  bool exportPicture(const QString& file, int bits = 8);

  // --- document: new canvas, layers --------------------------------------------------------
  /// File > New canvas (Ctrl+N): a non-modal dialog "newCanvasDialog" (size "canvasWidth" /
  /// "canvasHeight", paper colour "paperColour", a photo to paint over "photo", "paintLayer":
  /// start with a paint layer). Its OK makes the canvas (asking first about unsaved work).
  QDialog* showNewCanvasDialog();
  /// The Layers panel: one row per layer, top first, checked when visible; the current
  /// layer is the current row.
  QListWidget* layersList() const { return layers_list_; }
  /// What the panel's buttons do (all undoable): a paint layer above the current one,
  /// delete the current paint layer (and its strokes), move it up or down, its opacity.
  void addLayer();
  bool deleteLayer();
  bool moveLayer(int delta);
  void setLayerOpacity(int percent);
  /// The colour model new strokes are saved with: "" (L, the user's colour), "full" or
  /// "paper" (issue 14; the stroke's "colour_model"). Remembered.
  void setColourModel(const QString& model);
  QString colourModel() const;
  bool saveSession(const QString& file);
  bool openSession(const QString& file);
  /// Command line: open this session script once the library being loaded is in.
  void openSessionAfterLoad(const QString& file) { pending_session_ = file; }

  PaintSession& session() { return *session_; }
  CanvasView* canvasView() const { return view_; }
  /// The last message shown in the status bar (errors included).
  const QString& lastMessage() const { return last_message_; }
  const StrokeOutcome& lastOutcome() const { return last_outcome_; }
  /// Pen-up to the result on screen (synthesis, compositing, image update, repaint), ms.
  double lastStrokeLatencyMs() const { return last_latency_ms_; }

 public slots:
  void undo();
  void redo();
  void clearCanvas();
  void dryCanvas();

 signals:
  void libraryLoaded(bool ok);
  /// Around every autosave write: painted strokes in it (the crash test logs these).
  void autosaveStarting(int painted_strokes);
  void autosaved(int painted_strokes);
  /// After every pen-up: ok false when the stroke was refused (lastMessage() says why).
  void strokeFinished(bool ok);

 private slots:
  void onStroke(const QVector<QPointF>& points, const QVector<float>& pressure, const QVector<QPointF>& tilt);
  void onLibraryLoaded();
  void onProgress(int done, int total, const QString& medium);
  void showZoom(double zoom);

 private:
  void closeEvent(QCloseEvent* e) override;
  void buildUi();
  void buildStrokePanel();
  void buildLayersPanel();
  void updateLayersPanel();
  void layersEdited(const QString& what);
  void exportDialog();
  void showStrokePanel();
  void noteChange();
  void rememberColour(const QColor& c);
  void updateRecentColours();
  void changeWidth(double factor);
  void refreshAll();
  void refreshRect(const cv::Rect& rect);
  void updateControls();
  void updatePreview();
  void say(const QString& text, bool error = false);
  void showError(const QString& title, const QString& text);
  void chooseColour();
  void openLibraryDialog();
  void openSessionDialog();
  void openLibraryPrompted();
  bool saveSessionPrompted();
  void saveSessionDialog();
  void savePngDialog();

  std::unique_ptr<PaintSession> session_;
  std::vector<MediumInfo> media_;
  QFutureWatcher<LoadedLibrary>* watcher_ = nullptr;
  QString pending_session_;  // opened once a library has loaded (command line)

  CanvasView* view_ = nullptr;
  QScrollArea* scroll_ = nullptr;
  QComboBox* medium_box_ = nullptr;
  QPushButton* colour_button_ = nullptr;
  QSpinBox* width_box_ = nullptr;
  QCheckBox* smear_box_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* library_label_ = nullptr;
  QLabel* zoom_label_ = nullptr;
  QAction* paint_action_ = nullptr;
  QAction* smudge_action_ = nullptr;
  QAction* undo_action_ = nullptr;
  QAction* redo_action_ = nullptr;
  QAction* clear_action_ = nullptr;
  QAction* dry_action_ = nullptr;
  QAction* pick_action_ = nullptr;
  QAction* reroll_action_ = nullptr;
  QAction* repaint_action_ = nullptr;
  QAction* repaint_all_action_ = nullptr;
  QDoubleSpinBox* pressure_box_ = nullptr;
  QList<QToolButton*> recent_buttons_;
  QList<QAction*> recent_actions_;
  QList<QColor> recent_colours_;
  bool width_chosen_ = false;  // the user set a width: choosing a medium keeps it
  bool applying_medium_width_ = false;

  QDockWidget* layers_dock_ = nullptr;
  QListWidget* layers_list_ = nullptr;
  QSpinBox* layer_opacity_ = nullptr;
  QToolButton* delete_layer_ = nullptr;
  QToolButton* layer_up_ = nullptr;
  QToolButton* layer_down_ = nullptr;
  bool updating_layers_ = false;
  QComboBox* colour_model_box_ = nullptr;

  QDockWidget* stroke_dock_ = nullptr;
  QLabel* stroke_label_ = nullptr;
  QListWidget* pieces_ = nullptr;
  int selected_ = -1;

  std::unique_ptr<Autosave> autosave_;
  QTimer* autosave_timer_ = nullptr;
  std::uint64_t autosaved_rev_ = 0;
  QString session_file_;
  QString pending_recovery_dir_;  // a crashed session's folder, removed once recovered
  QString recovery_library_;

  Tool tool_ = Tool::Paint;
  QColor colour_{160, 48, 32};
  QString last_message_;
  StrokeOutcome last_outcome_;
  double last_latency_ms_ = 0;
};

}  // namespace realbrush::app
