// Camera: one worker thread per device handle, draining a job queue.
#include "realbrush/capture/camera.hpp"

#include <algorithm>
#include <cctype>
#include <ctime>

namespace realbrush::capture {

const char* toString(CameraErrorKind k) {
  switch (k) {
    case CameraErrorKind::NotFound: return "not found";
    case CameraErrorKind::Claimed: return "claimed by another process";
    case CameraErrorKind::Busy: return "busy";
    case CameraErrorKind::Disconnected: return "disconnected";
    case CameraErrorKind::NotSupported: return "not supported";
    case CameraErrorKind::NotCaptureDevice: return "not a capture device";
    case CameraErrorKind::NoDriver: return "no driver";
    case CameraErrorKind::Timeout: return "timeout";
    case CameraErrorKind::Io: return "I/O error";
    case CameraErrorKind::Other: return "error";
  }
  return "error";
}

std::string CameraInfo::spec() const {
  if (backend == "v4l2") return "v4l2:" + port;
  if (backend == "fake") return "fake:" + port;
  return port.empty() ? model : model + "@" + port;
}

std::vector<std::string> CameraDevice::listFiles() {
  throw CameraError(CameraErrorKind::NotSupported,
                    info().model + ": this camera does not support listing files");
}

Photo CameraDevice::downloadFile(const std::string&) {
  throw CameraError(CameraErrorKind::NotSupported,
                    info().model + ": this camera does not support downloading files");
}

Camera::Camera(std::unique_ptr<CameraDevice> device)
    : device_(std::move(device)), info_(device_->info()), worker_([this] { run(); }) {}

Camera::~Camera() {
  // Closing happens on the worker so the handle never crosses threads.
  auto closed = close();
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  worker_.join();
  try {
    closed.get();
  } catch (...) {
    // A failing close at destruction has nobody to tell.
  }
}

void Camera::enqueue(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  cv_.notify_one();
}

void Camera::run() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping and drained
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();  // packaged_task stores any exception in its future
  }
}

std::future<void> Camera::open() { return submit([](CameraDevice& d) { d.open(); }); }
std::future<void> Camera::close() { return submit([](CameraDevice& d) { d.close(); }); }
std::future<Photo> Camera::captureOne() { return submit([](CameraDevice& d) { return d.captureOne(); }); }
std::future<cv::Mat> Camera::liveViewFrame() {
  return submit([](CameraDevice& d) { return d.liveViewFrame(); });
}
std::future<std::vector<Property>> Camera::properties() {
  return submit([](CameraDevice& d) { return d.properties(); });
}
std::future<std::optional<Property>> Camera::property(const std::string& name) {
  return submit([name](CameraDevice& d) -> std::optional<Property> {
    for (auto& p : d.properties())
      if (p.name == name) return p;
    return std::nullopt;
  });
}
std::future<void> Camera::setProperty(const std::string& name, const std::string& value) {
  return submit([name, value](CameraDevice& d) { d.setProperty(name, value); });
}
std::future<std::vector<std::string>> Camera::listFiles() {
  return submit([](CameraDevice& d) { return d.listFiles(); });
}
std::future<Photo> Camera::downloadFile(const std::string& path) {
  return submit([path](CameraDevice& d) { return d.downloadFile(path); });
}

std::vector<CameraInfo> detectCameras() {
  std::vector<CameraInfo> all = detectGPhoto2Cameras();
  for (auto& v : listV4L2Devices()) all.push_back(std::move(v));
  return all;
}

std::unique_ptr<CameraDevice> makeCameraFromSpec(const std::string& spec) {
  if (spec.rfind("fake:", 0) == 0) {
    FakeCameraOptions o;
    o.folder = spec.substr(5);
    return makeFakeCamera(o);
  }
  if (spec.rfind("v4l2:", 0) == 0) return makeV4L2Camera(spec.substr(5));
  if (spec.rfind("/dev/video", 0) == 0) return makeV4L2Camera(spec);
  // Ports contain ':' but never '@'; models may contain neither reliably, so split at the last '@'.
  const auto at = spec.rfind('@');
  if (at == std::string::npos) return makeGPhoto2Camera(spec, "");
  return makeGPhoto2Camera(spec.substr(0, at), spec.substr(at + 1));
}

std::string nowIso8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

static std::string lowerExtension(const std::string& name) {
  auto dot = name.rfind('.');
  if (dot == std::string::npos) return {};
  std::string e = name.substr(dot + 1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

std::string guessFormat(const std::vector<std::uint8_t>& b, const std::string& name) {
  static const char* raw_ext[] = {"dng", "cr2", "cr3", "crw", "nef", "nrw", "arw", "srf", "sr2", "orf",
                                  "rw2", "raf", "pef", "srw", "raw", "rwl", "3fr", "erf", "kdc", "mrw", "x3f"};
  const std::string ext = lowerExtension(name);
  const bool raw_name = std::find(std::begin(raw_ext), std::end(raw_ext), ext) != std::end(raw_ext);
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "jpeg";
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "png";
  if (b.size() >= 4 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) ||
                        (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42)))
    return raw_name ? "raw" : "tiff";
  if (raw_name) return "raw";  // CR3, RAF, ORF (IIRO), RW2 (IIU) and friends
  return {};
}

}  // namespace realbrush::capture
