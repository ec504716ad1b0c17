// The canvas the runtime paints on (STYLE.md: a small interface, so the CLI, the Qt app and
// the tests supply their own pixels). One flattened raster plus a coverage mask C: the
// recursion assumption (§3), every stroke interacts with the flattened result only.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

#include "realbrush/runtime/color.hpp"

namespace realbrush::runtime {

class Canvas {
 public:
  virtual ~Canvas() = default;
  virtual cv::Size size() const = 0;
  /// Reads `rect` (inside the canvas) as CIELAB CV_32FC3 and coverage C as CV_8UC1 (255 =
  /// painted by some stroke).
  virtual void read(const cv::Rect& rect, cv::Mat& lab, cv::Mat& coverage) const = 0;
  /// Composites a stroke placed at `origin` (canvas px of its top-left): where q (CV_8UC1)
  /// is nonzero, pixel = (1 - alpha) pixel + alpha colour and C = 255. alpha is CV_32FC1 in
  /// 0..1, colour CV_32FC3 CIELAB, all three the same size. The part outside the canvas is
  /// clipped. Pixels where q is zero are never touched.
  virtual void composite(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha,
                         const cv::Mat& colour) = 0;
  /// The same with one colour for every pixel (a freshly synthesized stroke's ink).
  /// The default builds the colour image; implementations may do better.
  virtual void composite(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha, Lab colour);
  /// True when the background itself counts as paint for smearing and smudging (a
  /// photograph loaded as the canvas, Figure 18); coverage then reads as painted everywhere.
  virtual bool backgroundIsPaint() const { return false; }
  /// Opacity of the paint at each pixel of `rect` (CV_32FC1 0..1, accumulated over the
  /// strokes composited there: 1 - Π(1 - alpha)); 1 everywhere when the background is
  /// paint. Smearing un-composites the paint's own colour from it. The default reads
  /// coverage as fully opaque paint.
  virtual void readOpacity(const cv::Rect& rect, cv::Mat& opacity) const;
  /// The colour under the paint where the background is paper (CIELAB).
  virtual Lab paper() const { return Lab(100.f, 0.f, 0.f); }
  /// Where the paint is still wet (CV_8UC1, 255 = wet): what smearing and smudging move.
  /// Paint is wet from its composite() until dry(); a photo background that counts as paint
  /// is wet until dry(). The default: everything painted is wet.
  virtual void readWet(const cv::Rect& rect, cv::Mat& wet) const;
  /// The paint so far dries (charcoal and pastel: are fixed). Later strokes paint over it
  /// and composite with it, but neither smear nor smudge it.
  virtual void dry() = 0;
};

/// A canvas stored as square tiles allocated on first touch: memory and work per stroke are
/// proportional to what the stroke covers, never to the canvas size.
class TiledCanvas final : public Canvas {
 public:
  static constexpr int kMaxSide = 16384;
  static constexpr int kTileSize = 64;

  /// Plain paper of one colour. Throws std::invalid_argument for a size outside 1..kMaxSide.
  TiledCanvas(cv::Size size, Rgb8 paper);
  /// A photograph as background (CV_8UC3 BGR, resized to `size` by the caller).
  TiledCanvas(cv::Size size, const cv::Mat& background_bgr);
  ~TiledCanvas() override;
  /// A deep copy (tiles included): benchmarks and undo restore a canvas state with it.
  TiledCanvas(const TiledCanvas& other);
  TiledCanvas& operator=(const TiledCanvas&) = delete;

  cv::Size size() const override { return size_; }
  void read(const cv::Rect& rect, cv::Mat& lab, cv::Mat& coverage) const override;
  void composite(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha,
                 const cv::Mat& colour) override;
  void composite(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha, Lab colour) override;
  bool backgroundIsPaint() const override { return !background_bgr_.empty(); }
  void readOpacity(const cv::Rect& rect, cv::Mat& opacity) const override;
  Lab paper() const override { return paper_lab_; }
  void readWet(const cv::Rect& rect, cv::Mat& wet) const override;
  void dry() override;

  /// Tiles allocated so far (each kTileSize^2 pixels).
  std::size_t allocatedTiles() const;
  /// Tiles the last composite() changed.
  std::size_t lastTouchedTiles() const { return last_touched_; }

  /// The whole canvas as 8-bit BGR (for PNG) and its coverage mask C.
  cv::Mat toBgr() const;
  cv::Mat coverage() const;

 private:
  struct Tile;
  Tile& tile(int tx, int ty);
  const Tile* findTile(int tx, int ty) const;
  void initTile(Tile& t, int tx, int ty) const;
  cv::Rect tileRect(int tx, int ty) const;
  void compositeImpl(cv::Point origin, const cv::Mat& q, const cv::Mat& alpha, const cv::Mat* colour,
                     Lab uniform);
  enum class Layer { Opacity, Wet };
  /// One per-pixel layer of the tiles over `rect` (0 where no tile is allocated).
  void readLayer(const cv::Rect& rect, Layer layer, cv::Mat& out) const;
  void checkInside(const cv::Rect& rect) const;  ///< throws std::out_of_range

  cv::Size size_;
  int tiles_x_ = 0, tiles_y_ = 0;
  Lab paper_lab_;
  Rgb8 paper_rgb_;
  cv::Mat background_bgr_;  // empty for plain paper
  bool background_wet_ = true;  // a photo background is paint until dry()
  std::vector<std::unique_ptr<Tile>> tiles_;
  std::size_t last_touched_ = 0;
};

}  // namespace realbrush::runtime
