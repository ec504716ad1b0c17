// V4L2Camera: a webcam through libv4l2 (which converts the driver's pixel formats to RGB24).
#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/select.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

#include <libv4l2.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/capture/camera.hpp"

namespace realbrush::capture {
namespace {

int xioctl(int fd, unsigned long req, void* arg) {
  int r;
  do r = v4l2_ioctl(fd, req, arg);
  while (r == -1 && errno == EINTR);
  return r;
}

CameraError errnoError(int err, const std::string& dev, const std::string& op) {
  switch (err) {
    case ENOENT:
      return CameraError(CameraErrorKind::NotFound, dev + ": no such device (is the webcam plugged in?)");
    case ENOTTY:
    case EINVAL:
      if (op == "open")
        return CameraError(CameraErrorKind::NotCaptureDevice, dev + ": not a V4L2 device (it does not answer VIDIOC_QUERYCAP)");
      break;
    case ENXIO:
      return CameraError(CameraErrorKind::NoDriver, dev + ": device node has no driver behind it (module not loaded, or the device is gone)");
    case ENODEV:
      return CameraError(CameraErrorKind::Disconnected, dev + ": device was unplugged during " + op + "; plug it in and open it again");
    case EBUSY:
      return CameraError(CameraErrorKind::Busy, dev + ": device is busy (another program is streaming from it)");
    case EACCES:
    case EPERM:
      return CameraError(CameraErrorKind::Other, dev + ": permission denied (add yourself to the 'video' group)");
    default: break;
  }
  return CameraError(CameraErrorKind::Io, dev + ": " + op + " failed: " + std::strerror(err));
}

class V4L2Camera final : public CameraDevice {
 public:
  V4L2Camera(std::filesystem::path dev, V4L2Options o) : dev_(std::move(dev)), o_(o) {}
  ~V4L2Camera() override { close(); }

  CameraInfo info() const override { return {"v4l2", card_.empty() ? dev_.filename().string() : card_, dev_.string()}; }

  void open() override {
    if (fd_ >= 0) return;
    const std::string dev = dev_.string();
    const int fd = v4l2_open(dev.c_str(), O_RDWR | O_NONBLOCK);
    if (fd < 0) throw errnoError(errno, dev, "open");
    v4l2_capability cap{};
    if (xioctl(fd, VIDIOC_QUERYCAP, &cap) < 0) {
      const int err = errno;
      v4l2_close(fd);
      throw errnoError(err, dev, "open");
    }
    const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
      v4l2_close(fd);
      throw CameraError(CameraErrorKind::NotCaptureDevice,
                        dev + ": '" + reinterpret_cast<const char*>(cap.card) + "' is not a video capture device");
    }
    card_ = reinterpret_cast<const char*>(cap.card);
    fd_ = fd;
    setFormat();
  }

  void close() override {
    if (fd_ < 0) return;
    v4l2_close(fd_);
    fd_ = -1;
  }

  Photo captureOne() override {
    cv::Mat frame = grab();
    Photo p;
    cv::imencode(".png", frame, p.bytes);  // lossless: the frame as delivered
    p.format = "png";
    p.original_name = dev_.filename().string() + "-" + nowIso8601() + ".png";
    p.source = "v4l2";
    p.camera_model = card_;
    p.port = dev_.string();
    p.taken_at = nowIso8601();
    p.metadata_json = nlohmann::json{{"width", width_}, {"height", height_}}.dump();
    return p;
  }

  cv::Mat liveViewFrame() override { return grab(); }

  std::vector<Property> properties() override {
    requireOpen("properties");
    std::vector<Property> out;
    v4l2_queryctrl q{};
    q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
    while (xioctl(fd_, VIDIOC_QUERYCTRL, &q) == 0) {
      if (!(q.flags & V4L2_CTRL_FLAG_DISABLED) && q.type != V4L2_CTRL_TYPE_CTRL_CLASS) {
        v4l2_control c{};
        c.id = q.id;
        Property p;
        p.name = nameOf(reinterpret_cast<const char*>(q.name));
        p.label = reinterpret_cast<const char*>(q.name);
        p.read_only = (q.flags & V4L2_CTRL_FLAG_READ_ONLY) != 0;
        if (xioctl(fd_, VIDIOC_G_CTRL, &c) == 0) p.value = std::to_string(c.value);
        if (q.type == V4L2_CTRL_TYPE_INTEGER)
          p.choices = {std::to_string(q.minimum), std::to_string(q.maximum)};  // range ends
        out.push_back(p);
        ids_.emplace_back(p.name, q.id);
      }
      q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
    }
    return out;
  }

  void setProperty(const std::string& name, const std::string& value) override {
    requireOpen("setting properties");
    if (ids_.empty()) properties();
    auto it = std::find_if(ids_.begin(), ids_.end(), [&](auto& p) { return p.first == name; });
    if (it == ids_.end()) throw CameraError(CameraErrorKind::NotSupported, dev_.string() + ": no control '" + name + "'");
    v4l2_control c{};
    c.id = it->second;
    c.value = std::stoi(value);
    if (xioctl(fd_, VIDIOC_S_CTRL, &c) < 0) throw errnoError(errno, dev_.string(), "setting " + name);
  }

 private:
  static std::string nameOf(std::string label) {
    std::string n;
    for (char ch : label) n += std::isalnum(static_cast<unsigned char>(ch)) ? std::tolower(static_cast<unsigned char>(ch)) : '_';
    return n;
  }

  void requireOpen(const std::string& op) const {
    if (fd_ < 0) throw CameraError(CameraErrorKind::Disconnected, dev_.string() + ": device is not open (" + op + ")");
  }

  void setFormat() {
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = static_cast<std::uint32_t>(o_.width);
    f.fmt.pix.height = static_cast<std::uint32_t>(o_.height);
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_RGB24;  // libv4l2 converts from whatever the driver has
    f.fmt.pix.field = V4L2_FIELD_ANY;
    if (xioctl(fd_, VIDIOC_S_FMT, &f) < 0) throw errnoError(errno, dev_.string(), "setting the resolution");
    if (f.fmt.pix.pixelformat != V4L2_PIX_FMT_RGB24)
      throw CameraError(CameraErrorKind::NotSupported, dev_.string() + ": device cannot deliver RGB frames");
    width_ = static_cast<int>(f.fmt.pix.width);
    height_ = static_cast<int>(f.fmt.pix.height);
    bytesperline_ = static_cast<int>(f.fmt.pix.bytesperline ? f.fmt.pix.bytesperline : f.fmt.pix.width * 3);
    sizeimage_ = f.fmt.pix.sizeimage ? f.fmt.pix.sizeimage : static_cast<std::size_t>(bytesperline_) * height_;
  }

  cv::Mat grab() {
    requireOpen("streaming");
    std::vector<std::uint8_t> buf(sizeimage_);
    for (;;) {
      fd_set fds;
      FD_ZERO(&fds);
      FD_SET(fd_, &fds);
      timeval tv{o_.timeout_ms / 1000, (o_.timeout_ms % 1000) * 1000};
      const int s = select(fd_ + 1, &fds, nullptr, nullptr, &tv);
      if (s < 0 && errno == EINTR) continue;
      if (s < 0) throw streamError(errno);
      if (s == 0) throw CameraError(CameraErrorKind::Timeout, dev_.string() + ": no frame within " + std::to_string(o_.timeout_ms) + " ms");
      const auto n = v4l2_read(fd_, buf.data(), buf.size());
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (n < 0) throw streamError(errno);
      break;
    }
    cv::Mat rgb(height_, width_, CV_8UC3, buf.data(), static_cast<std::size_t>(bytesperline_));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    return bgr;
  }

  CameraError streamError(int err) {
    CameraError e = errnoError(err, dev_.string(), "streaming");
    if (err == ENODEV) close();  // the handle is dead; opening again re-checks the device
    return e;
  }

  std::filesystem::path dev_;
  V4L2Options o_;
  int fd_ = -1;
  std::string card_;
  int width_ = 0, height_ = 0, bytesperline_ = 0;
  std::size_t sizeimage_ = 0;
  std::vector<std::pair<std::string, std::uint32_t>> ids_;
};

}  // namespace

std::vector<CameraInfo> listV4L2Devices(const std::filesystem::path& dev_dir) {
  std::vector<CameraInfo> out;
  std::error_code ec;
  std::vector<std::filesystem::path> nodes;
  for (auto it = std::filesystem::directory_iterator(dev_dir, ec); !ec && it != std::filesystem::directory_iterator(); it.increment(ec))
    if (it->path().filename().string().rfind("video", 0) == 0) nodes.push_back(it->path());
  std::sort(nodes.begin(), nodes.end());
  for (auto& n : nodes) {
    // Only nodes that are capture devices: a webcam's metadata node is skipped.
    const int fd = v4l2_open(n.c_str(), O_RDWR | O_NONBLOCK);
    if (fd < 0) continue;
    v4l2_capability cap{};
    if (xioctl(fd, VIDIOC_QUERYCAP, &cap) == 0) {
      const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
      if (caps & V4L2_CAP_VIDEO_CAPTURE) out.push_back({"v4l2", reinterpret_cast<const char*>(cap.card), n.string()});
    }
    v4l2_close(fd);
  }
  return out;
}

std::unique_ptr<CameraDevice> makeV4L2Camera(const std::filesystem::path& device, V4L2Options o) {
  return std::make_unique<V4L2Camera>(device, o);
}

}  // namespace realbrush::capture
