// The picture being painted in rb-paint-app: one TiledCanvas, the strokes that made it (as
// rb-paint script strokes, so a saved session re-renders with rb-paint), and undo/redo by
// canvas snapshots. No Qt here: the widgets call it, the tests call it directly too.
#pragma once

#include <cstddef>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include "realbrush/runtime/canvas.hpp"
#include "realbrush/runtime/color.hpp"
#include "realbrush/runtime/geometry.hpp"
#include "realbrush/runtime/library_index.hpp"
#include "realbrush/runtime/painting.hpp"

namespace realbrush::app {

/// What the canvas starts as: plain paper, or a photograph (it counts as paint, Figure 18).
struct Background {
  runtime::Rgb8 paper{244, 239, 228};  ///< rb-paint's default "#f4efe4"
  std::filesystem::path photo;         ///< empty: plain paper
};

/// One stroke as the user drew it, canvas px.
struct StrokeInput {
  std::string tool = "paint";  ///< "paint" or "smudge"
  std::string medium;
  runtime::Rgb8 color{0, 0, 0};
  bool smear = true;
  float width = 20.f;             ///< base width, px
  runtime::Polyline points;
  std::vector<float> pressure;    ///< empty (mouse) or one per point, 0..1 (tablet)
};

struct StrokeOutcome {
  bool ok = false;
  std::string error;           ///< the runtime's message when !ok (the canvas is unchanged)
  cv::Rect rect;               ///< canvas px the stroke may have changed
  double milliseconds = 0;     ///< synthesis + compositing (paintScript)
  runtime::StrokeReport report;
};

class PaintSession {
 public:
  /// Snapshots kept for undo: at most kUndoDepth, and at most kUndoBytes of canvas copies
  /// (estimated from allocated tiles); the oldest go first.
  static constexpr std::size_t kUndoDepth = 40;
  static constexpr std::size_t kUndoBytes = std::size_t(768) << 20;

  /// Throws std::invalid_argument for a size outside 1..TiledCanvas::kMaxSide and
  /// std::runtime_error naming the photo when it cannot be read.
  PaintSession(cv::Size size, Background background = {});
  ~PaintSession();
  PaintSession(const PaintSession&) = delete;
  PaintSession& operator=(const PaintSession&) = delete;

  /// The media strokes are painted with. Not owned alone: the app's loader hands it over.
  void setLibrary(std::shared_ptr<runtime::LibraryIndex> library, std::filesystem::path file = {});
  bool hasLibrary() const { return library_ != nullptr; }
  const std::shared_ptr<runtime::LibraryIndex>& library() const { return library_; }
  const std::filesystem::path& libraryFile() const { return library_file_; }

  /// Validates the stroke as rb-paint would (parseScript), then paints it with
  /// runtime::paintScript on the session's canvas. The stroke's seed is its position in the
  /// session, so the saved script gives the same pixels. On failure nothing changes.
  StrokeOutcome paint(const StrokeInput& input, const runtime::PaintOptions& options = {});

  bool canUndo() const { return !undo_.empty(); }
  bool canRedo() const { return !redo_.empty(); }
  bool undo();
  bool redo();
  /// Back to the empty background (undoable).
  void clear();
  /// The paint so far dries: later strokes paint over it but neither smear nor smudge it
  /// (undoable; saved as a {"tool": "dry"} entry, which rb-paint also reads).
  void dry();

  const runtime::TiledCanvas& canvas() const { return *current_.canvas; }
  cv::Size size() const { return current_.canvas->size(); }
  const Background& background() const { return background_; }
  std::size_t strokeCount() const { return current_.strokes.size(); }
  std::size_t undoDepth() const { return undo_.size(); }

  /// The session as an rb-paint script (runtime/README.md, version 1). A photo background is
  /// written as an absolute path. "library" (ignored by rb-paint) names the library file.
  nlohmann::json script() const;
  /// Both write a temporary sibling and rename it over `file`: a failed write leaves an old
  /// file intact. Throw std::runtime_error naming the file and the cause.
  void saveScript(const std::filesystem::path& file) const;
  void savePng(const std::filesystem::path& file) const;

  /// A session from an rb-paint script, every stroke painted (as rb-paint would) with
  /// `library`. Throws ScriptError / std::runtime_error naming the file or stroke.
  static std::unique_ptr<PaintSession> fromScript(const std::filesystem::path& file,
                                                  std::shared_ptr<runtime::LibraryIndex> library,
                                                  std::filesystem::path library_file = {});

 private:
  struct State {
    std::unique_ptr<runtime::TiledCanvas> canvas;
    std::vector<nlohmann::json> strokes;
  };
  State copyOfCurrent() const;
  std::unique_ptr<runtime::TiledCanvas> freshCanvas() const;
  nlohmann::json canvasJson() const;
  void pushUndo(State s);

  Background background_;
  cv::Mat photo_bgr_;  // resized to the canvas, as rb-paint does
  std::shared_ptr<runtime::LibraryIndex> library_;
  std::filesystem::path library_file_;
  State current_;
  std::deque<State> undo_;
  std::vector<State> redo_;
};

/// Writes `file` by calling write(temp) on a temporary sibling (same extension) and renaming
/// it over `file` on success. Throws std::runtime_error naming `file` when write fails.
void writeAtomically(const std::filesystem::path& file, const std::function<bool(const std::filesystem::path&)>& write);

}  // namespace realbrush::app
