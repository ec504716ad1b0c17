// The studio's Capture view: a tethered camera (libgphoto2), a webcam (V4L2) or the fake
// camera, through capture::Camera, whose one worker thread does every device call. The GUI
// only queues jobs and polls their futures, so it never waits on a camera. Live view asks
// for the next frame as soon as one arrives (the device's own rate); Capture and a timed
// series store each photo with the device's properties (capture::storePhoto, on a worker);
// a camera holding files (a card, libgphoto2's Directory Browse) lists and downloads them.
// Failures show the capture library's message and what to do.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <QElapsedTimer>
#include <QImage>
#include <QString>
#include <QThreadPool>
#include <QWidget>

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QFormLayout;
class QGroupBox;
class QLabel;
class QListWidget;
class QPushButton;
class QSpinBox;
class QTimer;

namespace realbrush::capture {
class Camera;
class CameraDevice;
struct Photo;
}

namespace realbrush::studio {

class Filmstrip;

class CaptureView : public QWidget {
  Q_OBJECT

 public:
  explicit CaptureView(QWidget* parent = nullptr);
  ~CaptureView() override;

  void setLibrary(const QString& file);
  bool selectMedium(const QString& name);
  std::optional<std::int64_t> medium() const;

  /// Connects by rb-capture's spec: "MODEL@PORT" (gphoto2, e.g. "Directory Browse@disk:/x"),
  /// "/dev/videoN" or "v4l2:/dev/videoN", "fake:/folder". The result arrives later
  /// (connectedChanged, or the message says why not).
  void connectSpec(const QString& spec);
  /// Connects a device made elsewhere (a fake camera with injected failures, in tests).
  void connectDevice(std::unique_ptr<capture::CameraDevice> device);
  void disconnectCamera();
  bool connected() const { return connected_; }
  /// Jobs queued on the camera or photos being stored.
  bool busy() const { return !jobs_.empty() || storing_ > 0 || detecting_; }

  void setLiveView(bool on);
  bool liveView() const { return live_; }
  int liveFrames() const { return live_frames_; }
  double liveFps() const { return live_fps_; }
  const QImage& lastFrame() const { return frame_; }

  void captureOne();
  /// count photos, one every interval_s (the next is asked for once the last is stored).
  void startSeries(int count, double interval_s);
  void stopSeries();
  bool seriesRunning() const { return series_left_ > 0; }

  /// Lists the files on the camera (card / Directory Browse folder).
  void listCard();
  /// Downloads every listed file and stores it (duplicates are skipped by the library).
  void downloadAll();
  int cardFiles() const;

  /// Detects cameras (libgphoto2) and webcams (V4L2) on a worker; fills the camera list.
  void detect();
  QStringList detectedSpecs() const { return detected_; }

  QString messageText() const;
  /// Ids of the captures this view stored, in order.
  const std::vector<std::int64_t>& stored() const { return stored_; }
  int failures() const { return failures_; }
  /// The calibration recorded with each photo stored from now on (the Calibrate view's).
  void setCalibration(std::optional<std::int64_t> calibration_id);
  std::optional<std::int64_t> calibration() const { return calibration_; }
  bool thumbnailsLoading() const;

 signals:
  void connectedChanged(bool connected);
  void photoStored(std::int64_t capture_id);
  void cameraFailed(const QString& message);

 private:
  using Job = std::function<bool()>;  // true once done
  void poll();
  void whenDone(Job j);
  void say(const QString& text, bool error = false);
  void failed(const std::exception& e, const QString& doing);
  void requestFrame();
  void onConnected();
  void store(const capture::Photo& p);
  void shotDone();
  void showProperties();
  void connectChosen();

  QString file_;
  std::unique_ptr<capture::Camera> camera_;
  bool connected_ = false;
  bool live_ = false, frame_pending_ = false;
  int live_frames_ = 0;
  double live_fps_ = 0;
  QElapsedTimer fps_clock_;
  int fps_count_ = 0;
  QImage frame_;
  int series_left_ = 0, series_interval_ms_ = 0;
  int storing_ = 0, failures_ = 0;
  bool detecting_ = false;
  std::optional<std::int64_t> calibration_;
  QLabel* calibration_label_ = nullptr;
  std::vector<std::string> card_;
  std::vector<std::int64_t> stored_;
  QStringList detected_;
  std::deque<Job> jobs_;
  QThreadPool pool_;

  QTimer* poll_timer_ = nullptr;
  QComboBox* camera_combo_ = nullptr;
  QComboBox* medium_ = nullptr;
  QPushButton* detect_button_ = nullptr;
  QPushButton* connect_button_ = nullptr;
  QCheckBox* live_box_ = nullptr;
  QLabel* live_label_ = nullptr;
  QLabel* live_info_ = nullptr;
  QPushButton* capture_button_ = nullptr;
  QSpinBox* series_count_ = nullptr;
  QDoubleSpinBox* series_interval_ = nullptr;
  QPushButton* series_button_ = nullptr;
  QGroupBox* props_group_ = nullptr;
  QFormLayout* props_form_ = nullptr;
  QListWidget* card_list_ = nullptr;
  QPushButton* list_button_ = nullptr;
  QPushButton* download_button_ = nullptr;
  QLabel* message_ = nullptr;
  QListWidget* strip_ = nullptr;
  Filmstrip* film_ = nullptr;
};

}  // namespace realbrush::studio
