// The studio's centre: an exemplar's photo around its region, zoomable, with the marks drawn
// over it (region, foreground and background spines with their direction, the threshold
// mask) and the mouse tools that edit them. Edits are reported as whole new marks through
// signals; the window turns them into undo steps and hands the marks back with setMarks().
#pragma once

#include <QImage>
#include <QPointF>
#include <QWidget>

#include "realbrush/studio/marks.hpp"

class QMouseEvent;
class QPaintEvent;
class QWheelEvent;

namespace realbrush::studio {

enum class MarkTool { DrawSpine, MovePoints, Region };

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

  void setMarks(const Marks& m);
  const Marks& marks() const { return marks_; }
  void setTarget(SpineTarget t);
  SpineTarget target() const { return target_; }
  /// Shapes: the background spine is neither drawn nor editable.
  void setPair(bool pair);
  void setTool(MarkTool t) { tool_ = t; }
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

 protected:
  void paintEvent(QPaintEvent* e) override;
  void resizeEvent(QResizeEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void wheelEvent(QWheelEvent* e) override;

 private:
  void rebuildMaskImage();
  cv::Point2f clampToPhoto(cv::Point2f p) const;

  QImage photo_, mask_image_;
  cv::Point origin_{0, 0}, mask_origin_{0, 0};
  cv::Mat mask_;
  bool mask_visible_ = true;
  Marks marks_;
  SpineTarget target_ = SpineTarget::Foreground;
  bool pair_ = false;
  MarkTool tool_ = MarkTool::DrawSpine;
  bool editable_ = true;

  double scale_ = 1;
  QPointF offset_{0, 0};   // widget px of the displayed photo's top-left
  bool fitted_ = true;     // follow the widget's size until the user zooms

  enum class Drag { None, Draw, Move, Region, Pan } drag_ = Drag::None;
  runtime::Polyline path_;       // spine being drawn, capture px
  int moving_ = -1;              // index of the point being moved
  cv::Point2f region_from_, region_to_;
  QPointF pan_from_;
};

}  // namespace realbrush::studio
