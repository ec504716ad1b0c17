// FakeCamera: replays a folder of photos in name order, with injected failures, so the whole
// capture path above the device is tested without hardware.
#include <algorithm>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/capture/camera.hpp"

namespace realbrush::capture {
namespace {

std::vector<std::uint8_t> readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw CameraError(CameraErrorKind::Io, p.string() + ": cannot read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

class FakeCamera final : public CameraDevice {
 public:
  explicit FakeCamera(FakeCameraOptions o) : o_(std::move(o)) {}

  CameraInfo info() const override { return {"fake", o_.model, o_.folder.string()}; }

  void open() override {
    std::error_code ec;
    if (!std::filesystem::is_directory(o_.folder, ec))
      throw CameraError(CameraErrorKind::NotFound,
                        "fake camera: folder " + o_.folder.string() + " does not exist");
    files_.clear();
    for (auto& e : std::filesystem::directory_iterator(o_.folder))
      if (e.is_regular_file()) files_.push_back(e.path());
    std::sort(files_.begin(), files_.end());
    if (files_.empty())
      throw CameraError(CameraErrorKind::NotFound, "fake camera: folder " + o_.folder.string() + " holds no photos");
    open_ = true;
  }

  void close() override { open_ = false; }

  Photo captureOne() override {
    requireOpen("capture");
    const int shot = shots_++;
    for (const auto& f : o_.failures) {
      if (shot < f.at_shot || shot >= f.at_shot + f.times) continue;
      switch (f.what) {
        case FakeFailure::What::None: break;
        case FakeFailure::What::Busy:
          throw CameraError(CameraErrorKind::Busy, o_.model + ": camera is busy; try again in a moment");
        case FakeFailure::What::Claimed:
          throw CameraError(CameraErrorKind::Claimed, o_.model + ": camera is claimed by another process");
        case FakeFailure::What::DisconnectMidTransfer:
          // Like a real unplug: the handle is gone; the caller must reopen (re-detect).
          open_ = false;
          throw CameraError(CameraErrorKind::Disconnected,
                            o_.model + ": camera disconnected during the transfer of shot " +
                                std::to_string(shot + 1) + "; nothing was stored");
      }
    }
    const auto& file = files_[static_cast<std::size_t>(next_++) % files_.size()];
    return photoOf(file);
  }

  cv::Mat liveViewFrame() override {
    requireOpen("live view");
    const auto& file = files_[static_cast<std::size_t>(next_) % files_.size()];
    cv::Mat img = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (img.empty()) throw CameraError(CameraErrorKind::Io, file.string() + ": fake camera cannot decode it for live view");
    // Live view is small, like a real camera's preview stream.
    const double s = 640.0 / std::max(img.cols, img.rows);
    if (s < 1.0) cv::resize(img, img, cv::Size(), s, s, cv::INTER_AREA);
    return img;
  }

  std::vector<Property> properties() override {
    requireOpen("properties");
    return {{"iso", "ISO Speed", iso_, {"100", "200", "400", "800"}, false},
            {"shutterspeed", "Shutter Speed", shutter_, {"1/30", "1/60", "1/125", "1/250"}, false},
            {"serialnumber", "Serial Number", o_.serial, {}, true}};
  }

  void setProperty(const std::string& name, const std::string& value) override {
    requireOpen("setting properties");
    auto props = properties();
    auto it = std::find_if(props.begin(), props.end(), [&](const Property& p) { return p.name == name; });
    if (it == props.end())
      throw CameraError(CameraErrorKind::NotSupported, o_.model + ": no property '" + name + "'");
    if (it->read_only) throw CameraError(CameraErrorKind::NotSupported, o_.model + ": property '" + name + "' is read-only");
    if (std::find(it->choices.begin(), it->choices.end(), value) == it->choices.end())
      throw CameraError(CameraErrorKind::Other, o_.model + ": '" + value + "' is not a valid " + it->label);
    (name == "iso" ? iso_ : shutter_) = value;
  }

  std::vector<std::string> listFiles() override {
    requireOpen("listing files");
    std::vector<std::string> out;
    for (auto& f : files_) out.push_back(f.filename().string());
    return out;
  }

  Photo downloadFile(const std::string& path) override {
    requireOpen("download");
    for (auto& f : files_)
      if (f.filename() == path) return photoOf(f);
    throw CameraError(CameraErrorKind::NotFound, o_.model + ": no file '" + path + "' on the camera");
  }

 private:
  void requireOpen(const char* op) const {
    if (!open_) throw CameraError(CameraErrorKind::Disconnected, o_.model + ": camera is not open (" + op + ")");
  }

  Photo photoOf(const std::filesystem::path& file) const {
    Photo p;
    p.bytes = readFile(file);
    p.original_name = file.filename().string();
    p.format = guessFormat(p.bytes, p.original_name);
    p.source = "fake";
    p.camera_model = o_.model;
    p.camera_serial = o_.serial;
    p.port = o_.folder.string();
    p.taken_at = nowIso8601();
    p.metadata_json = nlohmann::json{{"iso", iso_}, {"shutterspeed", shutter_}}.dump();
    return p;
  }

  FakeCameraOptions o_;
  std::vector<std::filesystem::path> files_;
  bool open_ = false;
  int shots_ = 0, next_ = 0;
  std::string iso_ = "100", shutter_ = "1/125";
};

}  // namespace

std::unique_ptr<CameraDevice> makeFakeCamera(FakeCameraOptions options) {
  return std::make_unique<FakeCamera>(std::move(options));
}

}  // namespace realbrush::capture
