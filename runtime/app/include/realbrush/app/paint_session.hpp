// The picture being painted in rb-paint-app: one TiledCanvas, the strokes that made it (as
// rb-paint script strokes, so a saved session re-renders with rb-paint), and undo/redo by
// canvas snapshots. No Qt here: the widgets call it, the tests call it directly too.
#pragma once

#include <algorithm>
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
  /// Empty (mouse) or one per point: the pen's tilt, degrees (x right, y towards the user),
  /// as Qt reports it. Saved as the stroke's "tilt" array, which rb-paint ignores.
  std::vector<cv::Point2f> tilt;
  /// The layer it paints on (0: the background). PaintSession::paint sets it to the
  /// session's current layer.
  int layer = 0;
  /// "" (rb-paint's default, L), "L", "full" or "paper": saved as the stroke's "colour_model".
  std::string colour_model;
};

/// One layer of the session as the layers panel shows it (layer 0 is the background).
struct LayerInfo {
  std::string name;
  float opacity = 1.0f;
  bool visible = true;
};

/// What the app knows of one painted entry of the session besides its script JSON: where it
/// changed the canvas (for picking a stroke by a click) and the trace of its synthesis
/// (which exemplar pieces made it).
struct StrokeInfo {
  std::string tool;                ///< "paint", "smudge" or "dry"
  std::string medium;
  std::uint64_t seed = 0;
  cv::Rect rect;                   ///< canvas px; empty for "dry"
  cv::Mat changed;                 ///< CV_8UC1 over rect, 255 where the entry changed the canvas
  std::vector<runtime::SegmentTrace> segments;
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

  /// The entry on top at canvas pixel p: the last one that changed that pixel (dry entries
  /// change none), on a visible layer. -1 when no entry did.
  int strokeAt(cv::Point p) const;
  const StrokeInfo& info(std::size_t entry) const { return *current_.info.at(entry); }
  const nlohmann::json& entry(std::size_t i) const { return current_.strokes.at(i); }

  /// Re-synthesizes entry `index` (a paint or smudge stroke) with `seed`; the entries after
  /// it are repainted in order on the result. Undoable. Returns false with `error` set when
  /// the entry cannot be rerolled (the session is then unchanged).
  bool reroll(std::size_t index, std::uint64_t seed, std::string* error = nullptr);
  /// Repaints the paint strokes listed (all of them when `entries` is empty) with `medium`,
  /// keeping their paths, colours, widths, seeds and order; smudges keep their medium.
  /// Undoable; on failure nothing changes.
  bool repaintInMedium(const std::string& medium, const std::vector<std::size_t>& entries = {},
                       std::string* error = nullptr);
  /// A seed no entry of the session uses (for a reroll).
  std::uint64_t freshSeed() const;

  bool canUndo() const { return !undo_.empty(); }
  bool canRedo() const { return !redo_.empty(); }
  bool undo();
  bool redo();
  /// Back to the empty background (undoable).
  void clear();
  /// The paint so far dries: later strokes paint over it but neither smear nor smudge it
  /// (undoable; saved as a {"tool": "dry"} entry, which rb-paint also reads).
  /// Returns false (and records nothing) when no paint is wet.
  bool dry();

  /// The background layer's canvas (paper or photo; where every stroke paints in a session
  /// without paint layers).
  const runtime::TiledCanvas& canvas() const { return *current_.canvas; }

  // --- layers (runtime/README.md, "Layers") -------------------------------------------------
  // Layer 0 is the background; paint layers 1.. lie above it, bottom first. A stroke paints,
  // smears and smudges on its own layer only. Every change is undoable.
  std::size_t layerCount() const { return 1 + current_.paint.size(); }
  LayerInfo layer(std::size_t i) const;
  const runtime::TiledCanvas& layerCanvas(std::size_t i) const;
  /// Where paint() paints (not saved, not undone; kept inside 0..layerCount()-1).
  int currentLayer() const { return std::min<int>(current_layer_, static_cast<int>(layerCount()) - 1); }
  void setCurrentLayer(int i);
  /// A new empty paint layer at `position` (1..layerCount(); default: above the current one),
  /// made current. Returns its index.
  int addLayer(const std::string& name = {}, int position = -1);
  /// Deletes paint layer i (>= 1) and the strokes on it. False for the background.
  bool removeLayer(int i);
  /// Moves paint layer `from` to position `to` (both >= 1); the strokes keep their layer.
  bool moveLayer(int from, int to);
  bool setLayerOpacity(int i, float opacity);
  bool setLayerVisible(int i, bool visible);
  bool renameLayer(int i, const std::string& name);
  /// The picture as the layers flatten (runtime::flattenLayers) over `rect` (canvas px):
  /// 8-bit BGR, the background visible and opaque; BGRA otherwise (with_alpha) or, without,
  /// composited over white.
  cv::Mat flattened(const cv::Rect& rect, int depth = CV_8U, bool with_alpha = false) const;
  cv::Mat flattened() const { return flattened(cv::Rect({0, 0}, size())); }
  /// OpenRaster: every layer (the background opaque, paint layers straight alpha) with
  /// its name, opacity and visibility, and the flattened picture. Atomic; throws naming it.
  void saveOra(const std::filesystem::path& file) const;
  cv::Size size() const { return current_.canvas->size(); }
  const Background& background() const { return background_; }
  /// Entries of the script: strokes and "dry" entries.
  std::size_t strokeCount() const { return current_.strokes.size(); }
  /// Paint and smudge strokes only (what the status bar counts).
  std::size_t paintedStrokeCount() const;
  /// Has the session changed since it was last saved or opened (markSaved)? Undoing back to
  /// the saved state makes it unmodified again.
  bool modified() const { return current_.rev != saved_rev_; }
  void markSaved() { saved_rev_ = current_.rev; }
  void markUnsaved() { saved_rev_ = 0; }
  /// Changes with every edit, undo and redo (autosave compares it).
  std::uint64_t revision() const { return current_.rev; }
  std::size_t undoDepth() const { return undo_.size(); }

  /// The session as an rb-paint script (runtime/README.md, version 1). A photo background is
  /// written as an absolute path. "library" (ignored by rb-paint) names the library file.
  nlohmann::json script() const;
  /// Both write a temporary sibling and rename it over `file`: a failed write leaves an old
  /// file intact. Throw std::runtime_error naming the file and the cause.
  void saveScript(const std::filesystem::path& file) const;
  /// The flattened picture, 8 or 16 bits a channel (RGBA when the background is hidden or
  /// not opaque).
  void savePng(const std::filesystem::path& file, int bits = 8) const;

  /// A session from an rb-paint script, every stroke painted (as rb-paint would) with
  /// `library`. Throws ScriptError / std::runtime_error naming the file or stroke.
  static std::unique_ptr<PaintSession> fromScript(const std::filesystem::path& file,
                                                  std::shared_ptr<runtime::LibraryIndex> library,
                                                  std::filesystem::path library_file = {});

 private:
  struct PaintLayer {
    LayerInfo info;
    std::shared_ptr<runtime::TiledCanvas> canvas;  // shared with undo snapshots; cloned before painting
  };
  struct State {
    std::unique_ptr<runtime::TiledCanvas> canvas;
    std::vector<PaintLayer> paint;  // layers 1.., bottom first
    LayerInfo background{"Background"};
    std::vector<nlohmann::json> strokes;
    std::vector<std::shared_ptr<const StrokeInfo>> info;  // one per stroke
    std::uint64_t rev = 0;
  };
  State copyOfCurrent() const;
  static State copyOf(const State& s);
  /// Paints one entry (through a one-stroke script) on st as its next entry; on failure
  /// st.canvas is as it was and the message is returned. An entry that changes nothing (a
  /// finger through dry paint, a stroke off the canvas) is refused unless keep_no_op (a script
  /// opened from a file, a rebuild: kept, as rb-paint keeps them).
  std::string paintEntry(State& st, const nlohmann::json& entry, const runtime::PaintOptions& options,
                         StrokeOutcome* outcome = nullptr, bool keep_no_op = false) const;
  /// The current strokes with `entries` replaced, painted from the first entry that differs
  /// (starting from an undo snapshot that shares the prefix when there is one).
  bool rebuild(std::vector<nlohmann::json> entries, std::size_t first_changed, std::string* error);
  static std::uint64_t nextRev();
  std::unique_ptr<runtime::TiledCanvas> freshCanvas() const;
  nlohmann::json canvasJson() const;
  void pushUndo(State s);
  /// Applies `edit` to a copy of the current state; when it returns true the copy becomes
  /// current and the old state goes on the undo stack.
  bool editLayers(const std::function<bool(State&)>& edit);
  std::vector<runtime::LayerImage> layerImages(const State& st) const;
  int current_layer_ = 0;

  Background background_;
  cv::Mat photo_bgr_;  // resized to the canvas, as rb-paint does
  std::shared_ptr<runtime::LibraryIndex> library_;
  std::filesystem::path library_file_;
  State current_;
  std::deque<State> undo_;
  std::vector<State> redo_;
  std::uint64_t saved_rev_ = 0;
};

/// Writes `file` by calling write(temp) on a temporary sibling (same extension) and renaming
/// it over `file` on success. Throws std::runtime_error naming `file` when write fails.
void writeAtomically(const std::filesystem::path& file, const std::function<bool(const std::filesystem::path&)>& write);

}  // namespace realbrush::app
