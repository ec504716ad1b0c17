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
#include <QMainWindow>
#include <QString>

#include "realbrush/app/library_loader.hpp"
#include "realbrush/app/paint_session.hpp"

class QAction;
class QCheckBox;
class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QScrollArea;
class QSpinBox;

namespace realbrush::app {

class CanvasView;

enum class Tool { Paint, Smudge };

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

  bool savePng(const QString& file);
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
  /// After every pen-up: ok false when the stroke was refused (lastMessage() says why).
  void strokeFinished(bool ok);

 private slots:
  void onStroke(const QVector<QPointF>& points, const QVector<float>& pressure);
  void onLibraryLoaded();
  void onProgress(int done, int total, const QString& medium);
  void showZoom(double zoom);

 private:
  void buildUi();
  void refreshAll();
  void refreshRect(const cv::Rect& rect);
  void updateControls();
  void updatePreview();
  void say(const QString& text, bool error = false);
  void showError(const QString& title, const QString& text);
  void chooseColour();
  void openLibraryDialog();
  void openSessionDialog();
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

  Tool tool_ = Tool::Paint;
  QColor colour_{160, 48, 32};
  QString last_message_;
  StrokeOutcome last_outcome_;
  double last_latency_ms_ = 0;
};

}  // namespace realbrush::app
