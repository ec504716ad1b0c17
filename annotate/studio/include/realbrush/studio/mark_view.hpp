// The studio's centre: an exemplar's photo around its region, zoomable, with the marks drawn
// over it (region, foreground and background spines with their direction, the threshold
// mask) and the mouse tools that edit them. Edits are reported as whole new marks through
// signals; the window turns them into undo steps and hands the marks back with setMarks().
#pragma once

#include <algorithm>
#include <optional>
#include <vector>

#include <QColor>
#include <QImage>
#include <QPointF>
#include <QWidget>

#include "realbrush/studio/marks.hpp"

class QKeyEvent;
class QMouseEvent;
class QPaintEvent;
class QWheelEvent;

namespace realbrush::studio {

/// Brush: paints (left button) or erases (right button, or Erase mode) the active mask
/// override. AlignBefore: drag or arrow keys move a pair's "before" photo over this one.
enum class MarkTool { DrawSpine, MovePoints, Region, Brush, AlignBefore };

/// A mask tinted over the photo: nonzero pixels in `colour` (grey: alpha scaled by value).
struct Tint {
  cv::Mat mask;            ///< CV_8UC1
  cv::Point origin{0, 0};  ///< capture px of its top-left
  QColor colour;
  bool grey = false;
};

class MarkView : public QWidget {
  Q_OBJECT

 public:
  explicit MarkView(QWidget* parent = nullptr);

  /// The displayed part of the photo (8-bit BGR) and where its top-left lies in capture px.
  void setPhoto(const cv::Mat& bgr, cv::Point origin);
  void clearPhoto();
  bool hasPhoto() const { return !photo_.isNull(); }
  /// The threshold mask (CV_8UC1, in capture px from `origin`), tinted over the photo.
  void setMask(const cv::Mat& mask, cv::Point origin);
  const cv::Mat& mask() const { return mask_; }
  void setMaskVisible(bool on);
  /// More masks over the photo, drawn after the threshold mask in this order (pairs' B, F,
  /// the attenuation mask). Hidden with the mask.
  void setTints(std::vector<Tint> tints);
  const std::vector<Tint>& tints() const { return tints_; }

  // Brush. The mask a stroke starts from (the layer as shown: override or automatic) is
  // set by the window; a finished drag is reported whole by maskPainted().
  void setBrushMask(const cv::Mat& start, cv::Point origin, QColor colour, bool grey);
  void setBrushRadius(double capture_px);
  double brushRadius() const { return brush_radius_; }
  void setBrushErase(bool erase) { brush_erase_ = erase; }
  bool brushErase() const { return brush_erase_; }
  /// Value painted (attenuation: 1..255; binary masks 255).
  void setBrushValue(int v) { brush_value_ = static_cast<uchar>(std::clamp(v, 1, 255)); }

  // "Before" photo (pairs): its part around the region (8-bit BGR, origin in before-photo
  // px) and the offset it is drawn at (before px + offset = capture px).
  void setBefore(const cv::Mat& bgr, cv::Point origin);
  void clearBefore();
  bool hasBefore() const { return !before_.isNull(); }
  void setBeforeOffset(cv::Point2f offset);
  cv::Point2f beforeOffset() const { return before_offset_; }
  /// Drawn over the photo in the region: 0 = hidden .. 1 = the before photo only.
  void setBeforeOpacity(double o);
  /// Difference blending: aligned strokes cancel out to black.
  void setBeforeDifference(bool on);

  void setMarks(const Marks& m);
  const Marks& marks() const { return marks_; }
  void setTarget(SpineTarget t);
  SpineTarget target() const { return target_; }
  /// Shapes: the background spine is neither drawn nor editable.
  void setPair(bool pair);
  void setTool(MarkTool t);
  MarkTool tool() const { return tool_; }
  void setEditable(bool on);

  // Zoom: widget px per capture px. fit() shows the whole photo; the wheel zooms about the
  // cursor; a middle-button drag pans.
  void fit();
  void zoomBy(double factor, QPointF about);
  double zoom() const { return scale_; }
  /// Capture px <-> widget px under the current zoom and pan.
  QPointF toWidget(cv::Point2f capture_px) const;
  cv::Point2f toCapture(QPointF widget_px) const;

  QSize sizeHint() const override { return {800, 560}; }

 signals:
  void spineDrawn(SpineTarget target, const runtime::Polyline& spine);
  void spineEdited(SpineTarget target, const runtime::Polyline& spine);
  void regionDrawn(const cv::Rect& region);
  /// A brush drag finished: the whole new mask (CV_8UC1, as given to setBrushMask).
  void maskPainted(const cv::Mat& mask, bool erased);
  /// The before photo was dragged (nudged = false) or moved by an arrow key (true).
  void beforeMoved(cv::Point2f offset, bool nudged);
  /// Ctrl+wheel changed the brush radius.
  void brushRadiusChanged(double capture_px);

 protected:
  void paintEvent(QPaintEvent* e) override;
  void resizeEvent(QResizeEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void wheelEvent(QWheelEvent* e) override;
  void keyPressEvent(QKeyEvent* e) override;
  void leaveEvent(QEvent* e) override;

 private:
  void rebuildMaskImage();
  void rebuildBrushImage();
  void paintAt(cv::Point2f capture_px);
  cv::Point2f clampToPhoto(cv::Point2f p) const;

  QImage photo_, mask_image_;
  cv::Point origin_{0, 0}, mask_origin_{0, 0};
  cv::Mat mask_;
  bool mask_visible_ = true;
  std::vector<Tint> tints_;
  std::vector<QImage> tint_images_;

  cv::Mat brush_mask_;  // the stroke's working copy while dragging, else the start mask
  cv::Point brush_origin_{0, 0};
  QColor brush_colour_;
  bool brush_grey_ = false;
  QImage brush_image_;
  double brush_radius_ = 6;
  bool brush_erase_ = false, stroke_erases_ = false;
  uchar brush_value_ = 255;
  cv::Point2f brush_last_;
  std::optional<QPointF> hover_;

  QImage before_;
  cv::Point before_origin_{0, 0};
  cv::Point2f before_offset_{0, 0}, align_start_{0, 0};
  QPointF align_from_;
  double before_opacity_ = 0.5;
  bool before_difference_ = false;
  Marks marks_;
  SpineTarget target_ = SpineTarget::Foreground;
  bool pair_ = false;
  MarkTool tool_ = MarkTool::DrawSpine;
  bool editable_ = true;

  double scale_ = 1;
  QPointF offset_{0, 0};   // widget px of the displayed photo's top-left
  bool fitted_ = true;     // follow the widget's size until the user zooms

  enum class Drag { None, Draw, Move, Region, Pan, Paint, Align } drag_ = Drag::None;
  runtime::Polyline path_;       // spine being drawn, capture px
  int moving_ = -1;              // index of the point being moved
  cv::Point2f region_from_, region_to_;
  QPointF pan_from_;
};

}  // namespace realbrush::studio
