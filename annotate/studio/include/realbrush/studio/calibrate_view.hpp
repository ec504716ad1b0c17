// The studio's Calibrate view, a guided step: choose (in the filmstrip) the photo of the white
// card or blank sheet, then the photo of the marker sheet; Compute runs capture's
// computeCalibration on a worker and shows the white gains, the flat-field map and the marker
// sheet before and after (flat field, white, rectified), with the error figures. Store adds
// the calibration to the library; the Capture view then records it with every photo it stores.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include <QImage>
#include <QThreadPool>
#include <QWidget>

class QComboBox;
class QLabel;
class QListWidget;
class QPushButton;

namespace realbrush::studio {

class Filmstrip;
struct CalibrationPreview;

class CalibrateView : public QWidget {
  Q_OBJECT

 public:
  explicit CalibrateView(QWidget* parent = nullptr);
  ~CalibrateView() override;
  void setLibrary(const QString& file);
  bool selectMedium(const QString& name);
  QListWidget* filmstrip() const { return strip_; }
  void setWhite(std::int64_t capture_id);
  void setMarkers(std::int64_t capture_id);
  /// Computes from the chosen photos on a worker (computed()).
  void compute();
  /// Adds the computed calibration to the library; its id (calibrationStored()).
  std::optional<std::int64_t> store();
  bool busy() const { return busy_; }
  QString figuresText() const;
  const QImage& after() const { return after_; }

 signals:
  void computed(bool ok);
  void calibrationStored(std::int64_t calibration_id);

 private:
  void updateControls();
  QString file_;
  std::optional<std::int64_t> white_, markers_;
  bool busy_ = false;
  std::shared_ptr<CalibrationPreview> result_;
  QImage after_;
  QThreadPool pool_;
  QComboBox* medium_ = nullptr;
  QLabel* white_label_ = nullptr;
  QLabel* markers_label_ = nullptr;
  QPushButton* white_button_ = nullptr;
  QPushButton* markers_button_ = nullptr;
  QPushButton* compute_button_ = nullptr;
  QPushButton* store_button_ = nullptr;
  QLabel* figures_ = nullptr;
  QLabel* flat_pane_ = nullptr;
  QLabel* before_pane_ = nullptr;
  QLabel* after_pane_ = nullptr;
  QListWidget* strip_ = nullptr;
  Filmstrip* film_ = nullptr;
};

}  // namespace realbrush::studio
