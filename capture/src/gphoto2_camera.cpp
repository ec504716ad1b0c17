// GPhoto2Camera: tethered capture through libgphoto2. Every libgphoto2 call for one camera
// happens on its Camera's worker thread. Kept in its own file: gphoto2's headers define
// TRUE/FALSE, which clash with other C libraries' headers (FACTS.md).
#include <cstring>
#include <memory>

#include <gphoto2/gphoto2.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "realbrush/capture/camera.hpp"

namespace realbrush::capture {

CameraErrorKind gphoto2ErrorKind(int r) {
  switch (r) {
    case GP_ERROR_IO_USB_CLAIM:
    case GP_ERROR_IO_LOCK: return CameraErrorKind::Claimed;
    case GP_ERROR_CAMERA_BUSY: return CameraErrorKind::Busy;
    case GP_ERROR_NOT_SUPPORTED: return CameraErrorKind::NotSupported;
    case GP_ERROR_MODEL_NOT_FOUND:
    case GP_ERROR_UNKNOWN_PORT:
    case GP_ERROR_FILE_NOT_FOUND:
    case GP_ERROR_DIRECTORY_NOT_FOUND: return CameraErrorKind::NotFound;
    case GP_ERROR_TIMEOUT: return CameraErrorKind::Timeout;
    case GP_ERROR_IO:
    case GP_ERROR_IO_READ:
    case GP_ERROR_IO_WRITE:
    case GP_ERROR_IO_USB_FIND:
    case GP_ERROR_IO_USB_CLEAR_HALT:
    case GP_ERROR_IO_INIT:
    case GP_ERROR_CORRUPTED_DATA: return CameraErrorKind::Disconnected;
    default: return CameraErrorKind::Other;
  }
}

std::string gphoto2ErrorMessage(int r, const std::string& op) {
  switch (gphoto2ErrorKind(r)) {
    case CameraErrorKind::Claimed:
      return op + ": camera is claimed by another process (the desktop's gphoto2 volume monitor, "
                  "gvfs-gphoto2-volume-monitor): quit it, e.g. `pkill -f gvfs-gphoto2-volume-monitor`, "
                  "or unmount the camera in the file manager, then try again";
    case CameraErrorKind::Busy:
      return op + ": camera is busy (still writing the last photo or focusing); try again in a moment";
    case CameraErrorKind::NotSupported:
      return "this camera does not support " + op +
             " through libgphoto2. A real camera: put it in PC/PTP (remote) mode and check `gphoto2 --abilities` "
             "lists capture; a 'Directory Browse' camera: check its folder exists";
    case CameraErrorKind::NotFound:
      return op + ": " + gp_result_as_string(r) + "; run `rb-capture detect` to see the connected cameras and ports";
    case CameraErrorKind::Timeout: return op + ": camera did not answer in time (" + gp_result_as_string(r) + ")";
    case CameraErrorKind::Disconnected:
      return op + ": camera disconnected or the transfer broke off (" + std::string(gp_result_as_string(r)) +
             "); nothing was stored. Check the cable, then detect again";
    default:
      return op + ": " + gp_result_as_string(r) + " (libgphoto2 error " + std::to_string(r) +
             "). Is the camera connected, switched on and in PC/PTP mode? `rb-capture detect` lists the cameras "
             "libgphoto2 sees, with the --camera 'MODEL@PORT' to give";
  }
}

namespace {

[[noreturn]] void fail(int r, const std::string& op) {
  throw CameraError(gphoto2ErrorKind(r), gphoto2ErrorMessage(r, op));
}

void check(int r, const std::string& op) {
  if (r < GP_OK) fail(r, op);
}

struct ContextDeleter { void operator()(GPContext* c) const { gp_context_unref(c); } };
struct ListDeleter { void operator()(CameraList* l) const { gp_list_free(l); } };
struct FileDeleter { void operator()(CameraFile* f) const { gp_file_unref(f); } };
struct WidgetDeleter { void operator()(CameraWidget* w) const { gp_widget_free(w); } };
struct AbilitiesDeleter { void operator()(CameraAbilitiesList* a) const { gp_abilities_list_free(a); } };
struct PortListDeleter { void operator()(GPPortInfoList* p) const { gp_port_info_list_free(p); } };
using ContextPtr = std::unique_ptr<GPContext, ContextDeleter>;
using ListPtr = std::unique_ptr<CameraList, ListDeleter>;
using FilePtr = std::unique_ptr<CameraFile, FileDeleter>;

ListPtr newList() {
  CameraList* l = nullptr;
  check(gp_list_new(&l), "listing");
  return ListPtr(l);
}

std::string widgetValue(CameraWidget* w) {
  CameraWidgetType type;
  gp_widget_get_type(w, &type);
  switch (type) {
    case GP_WIDGET_TEXT:
    case GP_WIDGET_RADIO:
    case GP_WIDGET_MENU: {
      const char* v = nullptr;
      if (gp_widget_get_value(w, &v) == GP_OK && v) return v;
      return {};
    }
    case GP_WIDGET_RANGE: {
      float f = 0;
      gp_widget_get_value(w, &f);
      return std::to_string(f);
    }
    case GP_WIDGET_TOGGLE:
    case GP_WIDGET_DATE: {
      int i = 0;
      gp_widget_get_value(w, &i);
      return std::to_string(i);
    }
    default: return {};
  }
}

void collectWidgets(CameraWidget* w, std::vector<Property>& out) {
  const int n = gp_widget_count_children(w);
  if (n > 0) {
    for (int i = 0; i < n; ++i) {
      CameraWidget* c = nullptr;
      if (gp_widget_get_child(w, i, &c) == GP_OK) collectWidgets(c, out);
    }
    return;
  }
  CameraWidgetType type;
  gp_widget_get_type(w, &type);
  if (type == GP_WIDGET_WINDOW || type == GP_WIDGET_SECTION || type == GP_WIDGET_BUTTON) return;
  Property p;
  const char* s = nullptr;
  if (gp_widget_get_name(w, &s) == GP_OK && s) p.name = s;
  if (gp_widget_get_label(w, &s) == GP_OK && s) p.label = s;
  int ro = 0;
  gp_widget_get_readonly(w, &ro);
  p.read_only = ro != 0;
  p.value = widgetValue(w);
  if (type == GP_WIDGET_RADIO || type == GP_WIDGET_MENU) {
    const int nc = gp_widget_count_choices(w);
    for (int i = 0; i < nc; ++i)
      if (gp_widget_get_choice(w, i, &s) == GP_OK && s) p.choices.push_back(s);
  }
  out.push_back(std::move(p));
}

class GPhoto2Camera final : public CameraDevice {
 public:
  GPhoto2Camera(std::string model, std::string port) : model_(std::move(model)), port_(std::move(port)) {}
  ~GPhoto2Camera() override { close(); }

  CameraInfo info() const override { return {"gphoto2", model_, port_}; }

  void open() override {
    if (cam_) return;
    ctx_.reset(gp_context_new());
    if (port_.empty()) port_ = findPortOf(model_);

    ::Camera* cam = nullptr;
    check(gp_camera_new(&cam), "open " + model_);
    std::unique_ptr<::Camera, int (*)(::Camera*)> guard(cam, gp_camera_unref);

    CameraAbilitiesList* al_raw = nullptr;
    check(gp_abilities_list_new(&al_raw), "open " + model_);
    std::unique_ptr<CameraAbilitiesList, AbilitiesDeleter> al(al_raw);
    check(gp_abilities_list_load(al.get(), ctx_.get()), "loading camera drivers");
    const int ai = gp_abilities_list_lookup_model(al.get(), model_.c_str());
    if (ai < GP_OK)
      throw CameraError(CameraErrorKind::NotFound,
                        "libgphoto2 knows no camera model '" + model_ + "' (see `gphoto2 --list-cameras`)");
    CameraAbilities a;
    check(gp_abilities_list_get_abilities(al.get(), ai, &a), "open " + model_);
    check(gp_camera_set_abilities(cam, a), "open " + model_);

    GPPortInfoList* pl_raw = nullptr;
    check(gp_port_info_list_new(&pl_raw), "open " + model_);
    std::unique_ptr<GPPortInfoList, PortListDeleter> pl(pl_raw);
    check(gp_port_info_list_load(pl.get()), "loading port drivers");
    const int pi = gp_port_info_list_lookup_path(pl.get(), port_.c_str());
    if (pi < GP_OK)
      throw CameraError(CameraErrorKind::NotFound, model_ + ": no such port '" + port_ + "'");
    GPPortInfo info;
    check(gp_port_info_list_get_info(pl.get(), pi, &info), "open " + model_);
    check(gp_camera_set_port_info(cam, info), "open " + model_);

    const int r = gp_camera_init(cam, ctx_.get());
    if (r < GP_OK) fail(r, "open " + model_ + " on " + port_);
    cam_ = guard.release();
    serial_ = singleConfig("serialnumber").value_or("");
  }

  void close() override {
    if (!cam_) return;
    gp_camera_exit(cam_, ctx_.get());
    gp_camera_unref(cam_);
    cam_ = nullptr;
  }

  Photo captureOne() override {
    requireOpen("capture");
    CameraFilePath path{};
    const int r = gp_camera_capture(cam_, GP_CAPTURE_IMAGE, &path, ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, "capture");
    Photo p = download(path.folder, path.name);
    p.metadata_json = propertiesJson();
    return p;
  }

  cv::Mat liveViewFrame() override {
    requireOpen("live view");
    CameraFile* f = nullptr;
    check(gp_file_new(&f), "live view");
    FilePtr file(f);
    const int r = gp_camera_capture_preview(cam_, f, ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, "live view");
    const char* data = nullptr;
    unsigned long size = 0;
    check(gp_file_get_data_and_size(f, &data, &size), "live view");
    cv::Mat buf(1, static_cast<int>(size), CV_8UC1, const_cast<char*>(data));
    cv::Mat img = cv::imdecode(buf, cv::IMREAD_COLOR);
    if (img.empty()) throw CameraError(CameraErrorKind::Io, model_ + ": live view frame is not a decodable image");
    return img;
  }

  std::vector<Property> properties() override {
    requireOpen("reading properties");
    CameraWidget* w = nullptr;
    const int r = gp_camera_get_config(cam_, &w, ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, "reading properties");
    std::unique_ptr<CameraWidget, WidgetDeleter> root(w);
    std::vector<Property> out;
    collectWidgets(w, out);
    return out;
  }

  void setProperty(const std::string& name, const std::string& value) override {
    requireOpen("setting properties");
    CameraWidget* w = nullptr;
    int r = gp_camera_get_single_config(cam_, name.c_str(), &w, ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, "setting property '" + name + "'");
    std::unique_ptr<CameraWidget, WidgetDeleter> guard(w);
    CameraWidgetType type;
    gp_widget_get_type(w, &type);
    switch (type) {
      case GP_WIDGET_RANGE: {
        float f = std::stof(value);
        r = gp_widget_set_value(w, &f);
        break;
      }
      case GP_WIDGET_TOGGLE:
      case GP_WIDGET_DATE: {
        int i = std::stoi(value);
        r = gp_widget_set_value(w, &i);
        break;
      }
      default: r = gp_widget_set_value(w, value.c_str());
    }
    if (r < GP_OK) fail(r, "setting property '" + name + "' to '" + value + "'");
    r = gp_camera_set_single_config(cam_, name.c_str(), w, ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, "setting property '" + name + "' to '" + value + "'");
  }

  std::vector<std::string> listFiles() override {
    requireOpen("listing files");
    // The card may have changed since the last look; libgphoto2 caches listings.
    gp_filesystem_reset(cam_->fs);
    std::vector<std::string> out;
    listFolder("/", out);
    return out;
  }

  Photo downloadFile(const std::string& path) override {
    requireOpen("download");
    const auto slash = path.rfind('/');
    std::string folder = slash == std::string::npos || slash == 0 ? "/" : path.substr(0, slash);
    std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
    Photo p = download(folder, name);
    return p;
  }

 private:
  void requireOpen(const std::string& op) const {
    if (!cam_) throw CameraError(CameraErrorKind::Disconnected, model_ + ": camera is not open (" + op + ")");
  }

  // After a broken transfer the handle is dead: drop it so the next open re-detects.
  [[noreturn]] void failAndMaybeClose(int r, const std::string& op) {
    if (gphoto2ErrorKind(r) == CameraErrorKind::Disconnected) close();
    fail(r, op);
  }

  static std::string findPortOf(const std::string& model) {
    for (const auto& c : detectGPhoto2Cameras())
      if (c.model == model) return c.port;
    throw CameraError(CameraErrorKind::NotFound,
                      "no camera '" + model + "' is connected (is it switched on and in PC/PTP mode?)");
  }

  void listFolder(const std::string& folder, std::vector<std::string>& out) {
    ListPtr files = newList();
    int r = gp_camera_folder_list_files(cam_, folder.c_str(), files.get(), ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, "listing " + folder);
    for (int i = 0; i < gp_list_count(files.get()); ++i) {
      const char* n = nullptr;
      gp_list_get_name(files.get(), i, &n);
      out.push_back(folder == "/" ? "/" + std::string(n) : folder + "/" + n);
    }
    ListPtr dirs = newList();
    r = gp_camera_folder_list_folders(cam_, folder.c_str(), dirs.get(), ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, "listing " + folder);
    for (int i = 0; i < gp_list_count(dirs.get()); ++i) {
      const char* n = nullptr;
      gp_list_get_name(dirs.get(), i, &n);
      listFolder(folder == "/" ? "/" + std::string(n) : folder + "/" + n, out);
    }
  }

  Photo download(const std::string& folder, const std::string& name) {
    CameraFile* f = nullptr;
    check(gp_file_new(&f), "download");
    FilePtr file(f);
    const std::string what = "download of " + folder + (folder == "/" ? "" : "/") + name;
    const int r = gp_camera_file_get(cam_, folder.c_str(), name.c_str(), GP_FILE_TYPE_NORMAL, f, ctx_.get());
    if (r < GP_OK) failAndMaybeClose(r, what);
    const char* data = nullptr;
    unsigned long size = 0;
    check(gp_file_get_data_and_size(f, &data, &size), what);
    Photo p;
    p.bytes.assign(reinterpret_cast<const std::uint8_t*>(data), reinterpret_cast<const std::uint8_t*>(data) + size);
    p.original_name = name;
    p.format = guessFormat(p.bytes, name);
    p.source = "gphoto2";
    p.camera_model = model_;
    p.camera_serial = serial_;
    p.port = port_;
    p.taken_at = nowIso8601();
    return p;
  }

  std::optional<std::string> singleConfig(const char* name) {
    CameraWidget* w = nullptr;
    if (gp_camera_get_single_config(cam_, name, &w, ctx_.get()) < GP_OK) return std::nullopt;
    std::unique_ptr<CameraWidget, WidgetDeleter> guard(w);
    return widgetValue(w);
  }

  // A few settings worth keeping with the photo; cameras without config simply give none.
  std::string propertiesJson() {
    nlohmann::json j = nlohmann::json::object();
    for (const char* k : {"iso", "shutterspeed", "aperture", "f-number", "exposurecompensation", "whitebalance",
                          "focallength", "imageformat"})
      if (auto v = singleConfig(k)) j[k] = *v;
    return j.dump();
  }

  std::string model_, port_, serial_;
  ContextPtr ctx_;
  ::Camera* cam_ = nullptr;
};

}  // namespace

std::vector<CameraInfo> detectGPhoto2Cameras() {
  ContextPtr ctx(gp_context_new());
  ListPtr list = newList();
  const int r = gp_camera_autodetect(list.get(), ctx.get());
  if (r < GP_OK) fail(r, "camera detection");
  std::vector<CameraInfo> out;
  for (int i = 0; i < gp_list_count(list.get()); ++i) {
    const char *name = nullptr, *port = nullptr;
    gp_list_get_name(list.get(), i, &name);
    gp_list_get_value(list.get(), i, &port);
    out.push_back({"gphoto2", name ? name : "", port ? port : ""});
  }
  return out;
}

std::unique_ptr<CameraDevice> makeGPhoto2Camera(const std::string& model, const std::string& port) {
  return std::make_unique<GPhoto2Camera>(model, port);
}

}  // namespace realbrush::capture
