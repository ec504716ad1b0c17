// Cameras behind one interface: a tethered camera (libgphoto2), a webcam (V4L2) and a fake
// that replays a folder of photos. No libgphoto2 or V4L2 types appear here.
//
// A CameraDevice is synchronous and not thread-safe; a Camera owns one device and one worker
// thread that drains a job queue, so every call on the device handle happens on that thread
// (the way darktable tethers). Callers get std::futures; a failure arrives as CameraError.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace realbrush::capture {

/// What went wrong, for callers that react differently (retry on Busy, re-detect on
/// Disconnected). The message is what the user reads.
enum class CameraErrorKind {
  NotFound,          ///< no such camera / device node
  Claimed,           ///< another process holds the USB interface
  Busy,              ///< camera busy (still writing, autofocusing); retry later
  Disconnected,      ///< unplugged, or the transfer broke off
  NotSupported,      ///< the device cannot do this operation
  NotCaptureDevice,  ///< V4L2 node that is not a video capture device
  NoDriver,          ///< device node with no driver behind it
  Timeout,
  Io,
  Other,
};
const char* toString(CameraErrorKind k);

class CameraError : public std::runtime_error {
 public:
  CameraError(CameraErrorKind kind, const std::string& message)
      : std::runtime_error(message), kind_(kind) {}
  CameraErrorKind kind() const { return kind_; }

 private:
  CameraErrorKind kind_;
};

/// One detected device. `spec()` is what `rb-capture --camera` accepts back.
struct CameraInfo {
  std::string backend;  ///< "gphoto2", "v4l2", "fake"
  std::string model;    ///< gphoto2 model / V4L2 card name / fake folder name
  std::string port;     ///< "usb:001,004", "disk:/x", "/dev/video0", folder path
  std::string spec() const;
};

/// One photo as the device delivered it: the whole file, original bytes.
struct Photo {
  std::vector<std::uint8_t> bytes;
  std::string format;         ///< "jpeg", "png", "tiff", "raw" (guessed from the bytes)
  std::string original_name;  ///< file name on the camera / in the folder
  std::string source;         ///< "gphoto2", "v4l2", "fake"
  std::string camera_model, camera_serial, port;
  std::string taken_at;       ///< ISO 8601 UTC when the device delivered it
  std::string metadata_json = "{}";  ///< device properties at capture time
};

/// A device setting (exposure, ISO, aperture...).
struct Property {
  std::string name;    ///< key used by get/set ("iso", "shutterspeed", "exposure_absolute")
  std::string label;   ///< human-readable
  std::string value;   ///< current value as text
  std::vector<std::string> choices;  ///< allowed values, when enumerable
  bool read_only = false;
};

/// Synchronous device. Only the Camera's worker thread calls these.
class CameraDevice {
 public:
  virtual ~CameraDevice() = default;
  virtual CameraInfo info() const = 0;
  virtual void open() = 0;
  virtual void close() = 0;
  virtual Photo captureOne() = 0;
  /// A preview frame, BGR 8-bit.
  virtual cv::Mat liveViewFrame() = 0;
  virtual std::vector<Property> properties() = 0;
  virtual void setProperty(const std::string& name, const std::string& value) = 0;
  /// Files already on the device (card contents), as "folder/name" paths.
  virtual std::vector<std::string> listFiles();
  /// Downloads one file whole. Default: NotSupported.
  virtual Photo downloadFile(const std::string& path);
};

/// Owns a device and the one worker thread that touches it.
class Camera {
 public:
  explicit Camera(std::unique_ptr<CameraDevice> device);
  ~Camera();  ///< closes the device on the worker, then joins it
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  CameraInfo info() const { return info_; }
  std::future<void> open();
  std::future<void> close();
  std::future<Photo> captureOne();
  std::future<cv::Mat> liveViewFrame();
  std::future<std::vector<Property>> properties();
  /// One property by name; nullopt when the device has no such property.
  std::future<std::optional<Property>> property(const std::string& name);
  std::future<void> setProperty(const std::string& name, const std::string& value);
  std::future<std::vector<std::string>> listFiles();
  std::future<Photo> downloadFile(const std::string& path);

  /// Runs any job on the worker thread (for callers needing several steps in a row).
  template <class F>
  auto submit(F fn) -> std::future<decltype(fn(std::declval<CameraDevice&>()))> {
    using R = decltype(fn(std::declval<CameraDevice&>()));
    auto task = std::make_shared<std::packaged_task<R()>>(
        [this, fn = std::move(fn)]() mutable { return fn(*device_); });
    auto fut = task->get_future();
    enqueue([task] { (*task)(); });
    return fut;
  }

 private:
  void enqueue(std::function<void()> job);
  void run();

  std::unique_ptr<CameraDevice> device_;
  CameraInfo info_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stopping_ = false;
  std::thread worker_;
};

// --- fake camera ------------------------------------------------------------------------------
/// Failure injection for tests of everything above the camera.
struct FakeFailure {
  enum class What { None, DisconnectMidTransfer, Busy, Claimed };
  What what = What::None;
  int at_shot = 0;  ///< 0-based index of the captureOne call that fails
  int times = 1;    ///< how many consecutive calls fail from there
};
struct FakeCameraOptions {
  std::filesystem::path folder;  ///< photos replayed in name order, wrapping around
  std::string model = "Fake Camera";
  std::string serial = "FAKE0001";
  std::vector<FakeFailure> failures;
};
std::unique_ptr<CameraDevice> makeFakeCamera(FakeCameraOptions options);

// --- libgphoto2 ---------------------------------------------------------------------------------
/// Cameras libgphoto2 auto-detects (USB, plus any port the environment configures).
std::vector<CameraInfo> detectGPhoto2Cameras();
/// Opens by model ("Canon EOS 80D", "Directory Browse") and port ("usb:001,004",
/// "disk:/folder"); an empty port takes the first port where that model is detected.
std::unique_ptr<CameraDevice> makeGPhoto2Camera(const std::string& model, const std::string& port);
/// The user-facing message for a libgphoto2 result code during `operation`.
std::string gphoto2ErrorMessage(int gp_result, const std::string& operation);
CameraErrorKind gphoto2ErrorKind(int gp_result);

// --- V4L2 -------------------------------------------------------------------------------------
struct V4L2Options {
  int width = 1920, height = 1080;  ///< requested; the driver may pick the nearest
  int timeout_ms = 2000;            ///< per frame
};
/// /dev/video* nodes that answer VIDIOC_QUERYCAP as capture devices.
std::vector<CameraInfo> listV4L2Devices(const std::filesystem::path& dev_dir = "/dev");
std::unique_ptr<CameraDevice> makeV4L2Camera(const std::filesystem::path& device, V4L2Options o = {});

// --- by spec ----------------------------------------------------------------------------------
/// Everything detected: gphoto2 cameras, then V4L2 devices.
std::vector<CameraInfo> detectCameras();
/// "MODEL@PORT" or "MODEL" (gphoto2), "v4l2:/dev/video0" or "/dev/videoN", "fake:/folder".
std::unique_ptr<CameraDevice> makeCameraFromSpec(const std::string& spec);

/// ISO 8601 UTC of now ("2026-12-13T13:45:00Z").
std::string nowIso8601();
/// "jpeg", "png", "tiff", "raw" or "" from the first bytes (TIFF-based RAWs say "raw" only
/// when the name's extension says so).
std::string guessFormat(const std::vector<std::uint8_t>& bytes, const std::string& name = {});

}  // namespace realbrush::capture
