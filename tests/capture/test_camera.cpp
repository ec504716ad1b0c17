// Cameras: the fake's capture path into a library, the real libgphoto2 download path through
// the "Directory Browse" virtual camera, error messages, and the V4L2 error paths.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>

#include <cerrno>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "helpers.hpp"
#include "realbrush/capture/camera.hpp"
#include "realbrush/capture/import.hpp"

using namespace capture_test;
namespace rc = realbrush::capture;
using Kind = rc::CameraErrorKind;

namespace {

void threePhotos(const TempDir& d) {
  writeBytes(d / "IMG_0001.jpg", encode(".jpg", testPhoto(80, 60, 21)));
  writeBytes(d / "IMG_0002.jpg", encode(".jpg", testPhoto(80, 60, 22)));
  writeBytes(d / "IMG_0003.png", encode(".png", testPhoto(80, 60, 23)));
}

template <class F>
Kind kindOf(F&& f) {
  try {
    f();
  } catch (const rc::CameraError& e) {
    return e.kind();
  }
  ADD_FAILURE() << "no CameraError thrown";
  return Kind::Other;
}

template <class F>
std::string messageOf(F&& f) {
  try {
    f();
  } catch (const rc::CameraError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

// --- fake camera -------------------------------------------------------------------------------

TEST(FakeCamera, CapturedPhotosLandInTheLibraryWithHowTheyWereTaken) {
  TestLibrary t;
  TempDir d("fake");
  threePhotos(d);
  rc::FakeCameraOptions o;
  o.folder = d.path();
  o.model = "Fake EOS";
  o.serial = "SN42";
  rc::Camera cam(rc::makeFakeCamera(o));
  cam.open().get();
  cam.setProperty("iso", "200").get();
  std::vector<rc::ImportOutcome> out;
  for (int i = 0; i < 4; ++i) out.push_back(rc::storePhoto(t.lib, t.medium, cam.captureOne().get()));
  EXPECT_EQ(out[0].status, rc::ImportOutcome::Status::Imported);
  EXPECT_EQ(out[2].status, rc::ImportOutcome::Status::Imported);
  // The fake wraps around: the 4th shot repeats the 1st's bytes and is skipped.
  EXPECT_EQ(out[3].status, rc::ImportOutcome::Status::Duplicate) << out[3].message;
  ASSERT_EQ(t.lib.captures(t.medium).size(), 3u);
  const auto c = t.lib.capture(*out[0].capture_id);
  EXPECT_EQ(c.source, "fake");
  EXPECT_EQ(c.camera_model, "Fake EOS");
  EXPECT_EQ(c.camera_serial, "SN42");
  EXPECT_EQ(c.port, d.path().string());
  EXPECT_EQ(c.original_name, "IMG_0001.jpg");
  EXPECT_EQ(c.bytes, readBytes(d / "IMG_0001.jpg"));
  EXPECT_FALSE(c.taken_at.empty());
  EXPECT_EQ(nlohmann::json::parse(c.metadata_json).at("device").at("iso"), "200");
}

TEST(FakeCamera, EveryDeviceCallRunsOnTheCamerasOneWorkerThread) {
  TempDir d("thread");
  threePhotos(d);
  rc::FakeCameraOptions o;
  o.folder = d.path();
  rc::Camera cam(rc::makeFakeCamera(o));
  std::vector<std::future<std::thread::id>> ids;
  std::vector<std::thread> callers;
  std::mutex m;
  for (int i = 0; i < 4; ++i)
    callers.emplace_back([&] {
      auto f = cam.submit([](rc::CameraDevice&) { return std::this_thread::get_id(); });
      std::lock_guard lock(m);
      ids.push_back(std::move(f));
    });
  for (auto& c : callers) c.join();
  std::set<std::thread::id> seen;
  for (auto& f : ids) seen.insert(f.get());
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(*seen.begin(), std::this_thread::get_id());
}

TEST(FakeCamera, DisconnectMidTransferStoresNothingAndReopeningWorks) {
  TestLibrary t;
  TempDir d("unplug");
  threePhotos(d);
  rc::FakeCameraOptions o;
  o.folder = d.path();
  o.failures = {{rc::FakeFailure::What::DisconnectMidTransfer, 1, 1}};
  rc::Camera cam(rc::makeFakeCamera(o));
  cam.open().get();
  rc::storePhoto(t.lib, t.medium, cam.captureOne().get());
  const std::string msg = messageOf([&] { rc::storePhoto(t.lib, t.medium, cam.captureOne().get()); });
  EXPECT_NE(msg.find("disconnected"), std::string::npos) << msg;
  EXPECT_NE(msg.find("nothing was stored"), std::string::npos) << msg;
  EXPECT_EQ(t.lib.captures(t.medium).size(), 1u);  // no partial record
  // The handle is gone until the camera is opened again, as after a real unplug.
  EXPECT_EQ(kindOf([&] { cam.captureOne().get(); }), Kind::Disconnected);
  cam.open().get();
  EXPECT_EQ(rc::storePhoto(t.lib, t.medium, cam.captureOne().get()).status, rc::ImportOutcome::Status::Imported);
  EXPECT_EQ(t.lib.captures(t.medium).size(), 2u);
}

TEST(FakeCamera, BusyIsReportedAsBusyAndTheNextShotSucceeds) {
  TempDir d("busy");
  threePhotos(d);
  rc::FakeCameraOptions o;
  o.folder = d.path();
  o.failures = {{rc::FakeFailure::What::Busy, 0, 2}};
  rc::Camera cam(rc::makeFakeCamera(o));
  cam.open().get();
  EXPECT_EQ(kindOf([&] { cam.captureOne().get(); }), Kind::Busy);
  EXPECT_EQ(kindOf([&] { cam.captureOne().get(); }), Kind::Busy);
  EXPECT_EQ(cam.captureOne().get().original_name, "IMG_0001.jpg");
}

TEST(FakeCamera, PropertiesListSetAndRejectBadValues) {
  TempDir d("props");
  threePhotos(d);
  rc::FakeCameraOptions o;
  o.folder = d.path();
  rc::Camera cam(rc::makeFakeCamera(o));
  cam.open().get();
  cam.setProperty("shutterspeed", "1/60").get();
  bool found = false;
  for (const auto& p : cam.properties().get())
    if (p.name == "shutterspeed") found = p.value == "1/60";
  EXPECT_TRUE(found);
  EXPECT_EQ(cam.property("shutterspeed").get()->value, "1/60");
  EXPECT_FALSE(cam.property("no-such-thing").get().has_value());
  EXPECT_THROW(cam.setProperty("iso", "123456").get(), rc::CameraError);
  EXPECT_EQ(kindOf([&] { cam.setProperty("serialnumber", "x").get(); }), Kind::NotSupported);
  const cv::Mat live = cam.liveViewFrame().get();
  EXPECT_EQ(live.size(), cv::Size(80, 60));
}

TEST(FakeCamera, MissingFolderIsNotFound) {
  rc::FakeCameraOptions o;
  o.folder = "/nonexistent/rbcap-folder";
  rc::Camera cam(rc::makeFakeCamera(o));
  EXPECT_EQ(kindOf([&] { cam.open().get(); }), Kind::NotFound);
}

// --- libgphoto2, through the real library ------------------------------------------------------

TEST(GPhoto2, DirectoryBrowseDownloadIsByteIdenticalAndStoresCameraDetails) {
  TestLibrary t;
  TempDir card("card");
  rc::Camera cam(rc::makeCameraFromSpec("Directory Browse@disk:" + card.path().string()));
  cam.open().get();
  EXPECT_TRUE(cam.listFiles().get().empty());
  // Dropped in after opening: listing must see it (libgphoto2 caches listings).
  const auto bytes = encode(".jpg", testPhoto(96, 64, 31));
  writeBytes(card / "DSC_0042.jpg", bytes);
  const auto files = cam.listFiles().get();
  ASSERT_EQ(files.size(), 1u);
  EXPECT_EQ(files[0], "/DSC_0042.jpg");
  const rc::Photo p = cam.downloadFile(files[0]).get();
  EXPECT_EQ(p.bytes, bytes);
  EXPECT_EQ(p.format, "jpeg");
  EXPECT_EQ(p.source, "gphoto2");
  const auto o = rc::storePhoto(t.lib, t.medium, p);
  ASSERT_EQ(o.status, rc::ImportOutcome::Status::Imported) << o.message;
  const auto c = t.lib.capture(*o.capture_id);
  EXPECT_EQ(c.bytes, bytes);
  EXPECT_EQ(c.camera_model, "Directory Browse");
  EXPECT_EQ(c.port, "disk:" + card.path().string());
  EXPECT_EQ(c.original_name, "DSC_0042.jpg");
}

TEST(GPhoto2, UnsupportedOperationsSaySoClearly) {
  TempDir card("card2");
  rc::Camera cam(rc::makeGPhoto2Camera("Directory Browse", "disk:" + card.path().string()));
  cam.open().get();
  // Each says what it cannot do, then what to check (issue 18).
  const std::string cap = messageOf([&] { cam.captureOne().get(); });
  EXPECT_EQ(cap.rfind("this camera does not support capture", 0), 0u) << cap;
  EXPECT_NE(cap.find("check its folder exists"), std::string::npos) << cap;
  EXPECT_EQ(messageOf([&] { cam.liveViewFrame().get(); }).rfind("this camera does not support live view", 0), 0u);
  EXPECT_EQ(messageOf([&] { cam.properties().get(); }).rfind("this camera does not support reading properties", 0), 0u);
  EXPECT_EQ(kindOf([&] { cam.downloadFile("/missing.jpg").get(); }), Kind::NotFound);
  // Still usable after the errors.
  EXPECT_NO_THROW(cam.listFiles().get());
}

TEST(GPhoto2, UnknownModelAndMissingCameraAreNotFound) {
  rc::Camera unknown(rc::makeGPhoto2Camera("No Such Camera 3000", "usb:"));
  const std::string msg = messageOf([&] { unknown.open().get(); });
  EXPECT_NE(msg.find("No Such Camera 3000"), std::string::npos) << msg;
  // Nothing is plugged in here: opening a real model without a port finds no camera.
  rc::Camera absent(rc::makeGPhoto2Camera("Canon EOS 80D", ""));
  EXPECT_EQ(kindOf([&] { absent.open().get(); }), Kind::NotFound);
  EXPECT_NO_THROW(rc::detectGPhoto2Cameras());
}

TEST(GPhoto2, ErrorsUsersHitGetMessagesThatSayWhatToDo) {
  const std::string claimed = rc::gphoto2ErrorMessage(-53, "open Canon EOS 80D");  // GP_ERROR_IO_USB_CLAIM
  EXPECT_EQ(rc::gphoto2ErrorKind(-53), Kind::Claimed);
  EXPECT_NE(claimed.find("gvfs-gphoto2-volume-monitor"), std::string::npos);
  EXPECT_NE(claimed.find("pkill -f gvfs-gphoto2-volume-monitor"), std::string::npos);
  EXPECT_NE(claimed.find("unmount"), std::string::npos);
  EXPECT_EQ(rc::gphoto2ErrorKind(-110), Kind::Busy);  // GP_ERROR_CAMERA_BUSY
  EXPECT_NE(rc::gphoto2ErrorMessage(-110, "capture").find("busy"), std::string::npos);
  for (int io : {-7, -34, -52}) {  // GP_ERROR_IO, IO_READ, IO_USB_FIND: the cable came out
    EXPECT_EQ(rc::gphoto2ErrorKind(io), Kind::Disconnected) << io;
    EXPECT_NE(rc::gphoto2ErrorMessage(io, "capture").find("nothing was stored"), std::string::npos);
  }
  EXPECT_EQ(rc::gphoto2ErrorMessage(-6, "live view").rfind("this camera does not support live view", 0), 0u);
  EXPECT_NE(rc::gphoto2ErrorMessage(-6, "live view").find("PC/PTP"), std::string::npos);
  // A camera that is not there (GP_ERROR_BAD_PARAMETERS on open) names what to check.
  const std::string bad = rc::gphoto2ErrorMessage(-2, "open Canon EOS 80D on usb:001,004");
  EXPECT_NE(bad.find("Is the camera connected, switched on"), std::string::npos) << bad;
  EXPECT_NE(bad.find("rb-capture detect"), std::string::npos) << bad;
}

// --- V4L2 error paths (no video device can exist here) --------------------------------------------

TEST(V4L2, MissingDeviceIsNotFound) {
  rc::Camera cam(rc::makeV4L2Camera("/dev/video-rbcap-missing"));
  const std::string msg = messageOf([&] { cam.open().get(); });
  EXPECT_NE(msg.find("/dev/video-rbcap-missing: no such device"), std::string::npos) << msg;
  EXPECT_EQ(kindOf([&] { cam.open().get(); }), Kind::NotFound);
}

TEST(V4L2, RegularFileAndDevNullAreNotCaptureDevices) {
  TempDir d("v4l2");
  writeBytes(d / "video0", {1, 2, 3});
  for (const fs::path& p : {d / "video0", fs::path("/dev/null")}) {
    rc::Camera cam(rc::makeV4L2Camera(p));
    const std::string msg = messageOf([&] { cam.open().get(); });
    EXPECT_NE(msg.find("not a V4L2 device"), std::string::npos) << msg;
    EXPECT_EQ(kindOf([&] { cam.open().get(); }), Kind::NotCaptureDevice);
  }
  // Enumeration skips nodes that are not capture devices instead of failing.
  EXPECT_TRUE(rc::listV4L2Devices(d.path()).empty());
  EXPECT_NO_THROW(rc::listV4L2Devices());
}

TEST(V4L2, NodeWithoutADriverIsReportedAsSuch) {
  TempDir d("v4l2node");
  const fs::path node = d / "video7";
  // Major 81 is video4linux; with no module loaded, opening the node gives ENXIO.
  if (::mknod(node.c_str(), S_IFCHR | 0600, makedev(81, 7)) != 0)
    GTEST_SKIP() << "cannot create a device node here (" << std::strerror(errno) << "); needs root";
  rc::Camera cam(rc::makeV4L2Camera(node));
  const std::string msg = messageOf([&] { cam.open().get(); });
  EXPECT_NE(msg.find("no driver"), std::string::npos) << msg;
  EXPECT_EQ(kindOf([&] { cam.open().get(); }), Kind::NoDriver);
}

TEST(CameraSpec, SpecsPickTheBackend) {
  EXPECT_EQ(rc::makeCameraFromSpec("fake:/tmp/x")->info().backend, "fake");
  EXPECT_EQ(rc::makeCameraFromSpec("v4l2:/dev/video3")->info().port, "/dev/video3");
  const auto g = rc::makeCameraFromSpec("Nikon DSC D750@usb:001,004")->info();
  EXPECT_EQ(g.backend, "gphoto2");
  EXPECT_EQ(g.model, "Nikon DSC D750");
  EXPECT_EQ(g.port, "usb:001,004");
  EXPECT_EQ(g.spec(), "Nikon DSC D750@usb:001,004");
}
