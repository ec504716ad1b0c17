// The studio's Library, Import and Capture views (issue 16), driven through the window:
// a new library and medium, photos dropped into Import, the fake camera's live view and a
// timed series, its failures, and libgphoto2's Directory Browse camera. No fixture: photos
// are made here.
#include <filesystem>
#include <fstream>

#include <map>

#include <QApplication>
#include <QComboBox>
#include <QDropEvent>
#include <QListWidget>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QSignalSpy>
#include <QTabWidget>
#include <QTest>
#include <QTreeWidget>
#include <QUrl>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/capture/camera.hpp"
#include "realbrush/capture/import.hpp"
#include "realbrush/capture/sheet.hpp"
#include "realbrush/capture/split.hpp"
#include "realbrush/db/library.hpp"
#include "realbrush/studio/batch_view.hpp"
#include "realbrush/studio/calibrate_view.hpp"
#include "realbrush/studio/capture_view.hpp"
#include "realbrush/studio/import_view.hpp"
#include "realbrush/studio/library_view.hpp"
#include "realbrush/studio/split_view.hpp"
#include "realbrush/studio/studio_window.hpp"
#include "studio_test_support.hpp"

namespace fs = std::filesystem;
using namespace realbrush;
using studio::StudioWindow;
using View = StudioWindow::View;

namespace {

QString q(const fs::path& p) { return QString::fromStdString(p.string()); }

fs::path freshDir(const std::string& name) {
  const fs::path d = fs::path(REALBRUSH_STUDIO_TMP_DIR) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// A photo of a sheet with a dark stroke; `seed` moves the stroke (distinct bytes each).
cv::Mat strokePhoto(int seed, cv::Size size = {320, 240}) {
  cv::Mat img(size, CV_8UC3, cv::Scalar(228, 236, 242));
  const int y = 60 + 23 * (seed % 6);
  cv::line(img, {40, y}, {size.width - 40, y + 30}, cv::Scalar(110, 50, 20), 14, cv::LINE_AA);
  return img;
}

std::vector<std::uint8_t> writePhoto(const fs::path& file, const cv::Mat& img) {
  std::vector<std::uint8_t> bytes;
  cv::imencode(file.extension().string(), img, bytes);
  std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  return bytes;
}

void dropOn(QWidget* w, const QList<QUrl>& urls) {
  QMimeData mime;
  mime.setUrls(urls);
  const QPointF at(w->width() / 2.0, w->height() / 2.0);
  QDragEnterEvent enter(at.toPoint(), Qt::CopyAction, &mime, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(w, &enter);
  ASSERT_TRUE(enter.isAccepted()) << "the view refuses the drag";
  QDropEvent drop(at, Qt::CopyAction, &mime, Qt::LeftButton, Qt::NoModifier);
  QApplication::sendEvent(w, &drop);
}

class StudioViews : public ::testing::Test {
 protected:
  /// A window on a new library with one medium "oil".
  void newLibrary(const std::string& name) {
    file_ = test::tempLibraryPath(name);
    win_ = std::make_unique<StudioWindow>();
    win_->resize(1280, 820);
    win_->show();
    ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
    ASSERT_TRUE(win_->newLibrary(q(file_))) << win_->lastMessage().toStdString();
    ASSERT_TRUE(win_->addMedium("oil", "test medium").has_value()) << win_->lastMessage().toStdString();
  }
  std::vector<db::Capture> captures() const {
    const db::Library lib = db::Library::open(file_, db::OpenMode::ReadOnly);
    return lib.captures(lib.findMedium("oil")->id, true);
  }
  void waitCamera(studio::CaptureView* c, int ms = 20000) {
    ASSERT_TRUE(QTest::qWaitFor([&] { return !c->busy(); }, ms)) << c->messageText().toStdString();
  }

  fs::path file_;
  std::unique_ptr<StudioWindow> win_;
};

}  // namespace

TEST_F(StudioViews, NewLibraryAndMediumAreListedAndRemembered) {
  newLibrary("views_new");
  EXPECT_TRUE(fs::exists(file_));
  studio::LibraryView* lv = win_->libraryView();
  EXPECT_TRUE(lv->summary().contains("1 media, 0 photos, 0 exemplars")) << lv->summary().toStdString();
  ASSERT_EQ(lv->mediaTree()->topLevelItemCount(), 1);
  EXPECT_EQ(lv->mediaTree()->topLevelItem(0)->text(0), "oil");
  EXPECT_EQ(studio::LibraryView::recentLibraries().value(0), QString::fromStdString(fs::absolute(file_).string()));

  // Refused: an existing file, a bad medium name, a duplicate medium; nothing changes.
  EXPECT_FALSE(win_->newLibrary(q(file_)));
  EXPECT_TRUE(win_->lastMessage().contains("exists")) << win_->lastMessage().toStdString();
  EXPECT_FALSE(win_->addMedium("a/b").has_value());
  EXPECT_FALSE(win_->addMedium("oil").has_value());
  EXPECT_EQ(db::Library::open(file_, db::OpenMode::ReadOnly).media().size(), 1u);

  // A second library, then the first again from the recent list.
  const fs::path other = test::tempLibraryPath("views_new_other");
  ASSERT_TRUE(win_->newLibrary(q(other)));
  win_->showView(View::Library);
  QListWidget* recent = lv->recentList();
  ASSERT_GE(recent->count(), 2);
  EXPECT_EQ(recent->item(0)->data(Qt::UserRole).toString(), QString::fromStdString(fs::absolute(other).string()));
  EXPECT_EQ(recent->item(1)->data(Qt::UserRole).toString(), QString::fromStdString(fs::absolute(file_).string()));
  emit recent->itemActivated(recent->item(1));
  EXPECT_EQ(fs::absolute(win_->libraryFile().toStdString()), fs::absolute(file_));
  EXPECT_EQ(win_->currentView(), View::Import) << "a library with a medium and no exemplars opens on Import";
  win_->showView(View::Library);
  test::saveShot(win_.get(), "studio-library");
}

TEST_F(StudioViews, DroppedFolderImportsEachPhotoWithItsResultAndFilmstrip) {
  newLibrary("views_import");
  const fs::path dir = freshDir("import_photos");
  for (int i = 0; i < 3; ++i) writePhoto(dir / ("sheet-" + std::to_string(i) + ".png"), strokePhoto(i));
  writePhoto(dir / "sheet-3.jpg", strokePhoto(3));
  { std::ofstream(dir / "broken.jpg") << "not a JPEG at all"; }
  win_->showView(View::Import);
  studio::ImportView* iv = win_->importView();
  QSignalSpy done(iv, &studio::ImportView::importFinished);
  dropOn(iv, {QUrl::fromLocalFile(q(dir))});
  ASSERT_TRUE(iv->busy() || !done.isEmpty());
  ASSERT_TRUE(done.wait(30000));
  EXPECT_EQ(done.front().at(0).toInt(), 4);
  EXPECT_EQ(done.front().at(2).toInt(), 1);
  EXPECT_EQ(iv->progress()->value(), 5);
  EXPECT_EQ(iv->progress()->maximum(), 5);
  QTreeWidget* r = iv->results();
  ASSERT_EQ(r->topLevelItemCount(), 5);
  int failed = 0;
  for (int i = 0; i < 5; ++i) {
    QTreeWidgetItem* it = r->topLevelItem(i);
    if (it->text(0) == "broken.jpg") {
      ++failed;
      EXPECT_EQ(it->text(1), "failed");
      EXPECT_TRUE(it->text(2).contains("broken.jpg")) << it->text(2).toStdString();
    } else {
      EXPECT_EQ(it->text(1), "imported") << it->text(0).toStdString() << ": " << it->text(2).toStdString();
    }
  }
  EXPECT_EQ(failed, 1);
  EXPECT_EQ(captures().size(), 4u);

  // The filmstrip: every photo, each with its thumbnail; the chosen one's details.
  QListWidget* strip = iv->filmstrip();
  ASSERT_EQ(strip->count(), 4);
  ASSERT_TRUE(QTest::qWaitFor([&] { return !iv->thumbnailsLoading(); }, 20000));
  QTest::qWait(20);
  for (int i = 0; i < strip->count(); ++i) EXPECT_FALSE(strip->item(i)->icon().isNull()) << i;
  strip->setCurrentRow(0);
  EXPECT_TRUE(iv->exifText().contains("320 x 240")) << iv->exifText().toStdString();
  EXPECT_TRUE(iv->exifText().contains("polarity")) << iv->exifText().toStdString();
  test::saveShot(win_.get(), "studio-import");

  // The same file again is a duplicate; the library is unchanged.
  done.clear();
  dropOn(iv, {QUrl::fromLocalFile(q(dir / "sheet-1.png"))});
  ASSERT_TRUE(done.wait(30000));
  ASSERT_EQ(r->topLevelItemCount(), 1);
  EXPECT_EQ(r->topLevelItem(0)->text(1), "duplicate");
  EXPECT_EQ(captures().size(), 4u);
  EXPECT_TRUE(win_->libraryView()->summary().contains("4 photos")) << win_->libraryView()->summary().toStdString();
}

TEST_F(StudioViews, FakeCameraLiveViewRunsThroughATimedSeries) {
  newLibrary("views_capture");
  const fs::path dir = freshDir("fake_camera");
  for (int i = 0; i < 4; ++i) writePhoto(dir / ("IMG_" + std::to_string(100 + i) + ".png"), strokePhoto(i, {640, 480}));
  win_->showView(View::Capture);
  studio::CaptureView* cv = win_->captureView();
  QSignalSpy connected(cv, &studio::CaptureView::connectedChanged);
  cv->connectSpec(q("fake:" + dir.string()));
  EXPECT_FALSE(cv->connected()) << "connecting is asynchronous";
  ASSERT_TRUE(connected.wait(10000)) << cv->messageText().toStdString();
  ASSERT_TRUE(cv->connected());

  cv->setLiveView(true);
  ASSERT_TRUE(QTest::qWaitFor([&] { return cv->liveFrames() >= 3; }, 10000));
  EXPECT_FALSE(cv->lastFrame().isNull());
  const int frames_before = cv->liveFrames();
  QSignalSpy stored(cv, &studio::CaptureView::photoStored);
  cv->startSeries(3, 0.05);
  EXPECT_TRUE(cv->seriesRunning());
  ASSERT_TRUE(QTest::qWaitFor([&] { return !cv->seriesRunning(); }, 30000)) << cv->messageText().toStdString();
  EXPECT_EQ(stored.count(), 3) << cv->messageText().toStdString();
  EXPECT_GT(cv->liveFrames(), frames_before) << "live view kept running through the series";
  EXPECT_TRUE(cv->liveView());
  ASSERT_TRUE(QTest::qWaitFor([&] { return !cv->thumbnailsLoading(); }, 20000));
  QTest::qWait(20);
  test::saveShot(win_.get(), "studio-capture");
  cv->setLiveView(false);
  waitCamera(cv);

  const auto caps = captures();
  ASSERT_EQ(caps.size(), 3u);
  for (std::size_t i = 0; i < caps.size(); ++i) {
    EXPECT_EQ(caps[i].source, "fake");
    EXPECT_EQ(caps[i].camera_model, "Fake Camera");
    EXPECT_EQ(caps[i].original_name, "IMG_" + std::to_string(100 + i) + ".png");
    EXPECT_EQ(caps[i].width, 640);
    EXPECT_FALSE(caps[i].taken_at.empty());
  }
  EXPECT_EQ(cv->stored().size(), 3u);
  // Properties the camera offers are shown (the fake has ISO and shutter speed).
  EXPECT_NE(cv->findChild<QWidget*>("prop-iso"), nullptr);
  EXPECT_NE(cv->findChild<QWidget*>("prop-shutterspeed"), nullptr);
}

TEST_F(StudioViews, KnownCameraFailuresSayWhatToDo) {
  newLibrary("views_camera_failures");
  const fs::path dir = freshDir("fake_failing");
  for (int i = 0; i < 3; ++i) writePhoto(dir / ("IMG_" + std::to_string(i) + ".png"), strokePhoto(i));
  win_->showView(View::Capture);
  studio::CaptureView* cv = win_->captureView();
  capture::FakeCameraOptions o;
  o.folder = dir;
  using W = capture::FakeFailure::What;
  o.failures = {{W::Claimed, 0, 1}, {W::Busy, 1, 1}, {W::DisconnectMidTransfer, 2, 1}};
  QSignalSpy connected(cv, &studio::CaptureView::connectedChanged);
  cv->connectDevice(capture::makeFakeCamera(o));
  ASSERT_TRUE(connected.wait(10000));

  cv->captureOne();
  waitCamera(cv);
  EXPECT_TRUE(cv->messageText().contains("claimed")) << cv->messageText().toStdString();
  EXPECT_TRUE(cv->messageText().contains("pkill -f gvfs-gphoto2-volume-monitor")) << cv->messageText().toStdString();
  cv->captureOne();
  waitCamera(cv);
  EXPECT_TRUE(cv->messageText().contains("busy")) << cv->messageText().toStdString();
  EXPECT_TRUE(cv->messageText().contains("wait a moment")) << cv->messageText().toStdString();
  EXPECT_TRUE(cv->connected());
  cv->captureOne();
  waitCamera(cv);
  EXPECT_TRUE(cv->messageText().contains("not stored")) << cv->messageText().toStdString();
  EXPECT_TRUE(cv->messageText().contains("Detect and Connect again")) << cv->messageText().toStdString();
  EXPECT_FALSE(cv->connected()) << "an unplugged camera is let go";
  EXPECT_EQ(cv->failures(), 3);
  EXPECT_TRUE(captures().empty());
  test::saveShot(win_.get(), "studio-capture-unplugged");

  // A folder that is not there: the fake camera does not connect, and says so.
  cv->connectSpec("fake:/nonexistent/rb-studio-folder");
  waitCamera(cv);
  EXPECT_FALSE(cv->connected());
  EXPECT_TRUE(cv->messageText().contains("/nonexistent/rb-studio-folder")) << cv->messageText().toStdString();
}

// libgphoto2's virtual camera through the same view: the real library's open, listing and
// download; it cannot capture, and the view says so.
TEST_F(StudioViews, DirectoryBrowseCameraDetectsListsAndDownloads) {
  newLibrary("views_gphoto2");
  const fs::path card = freshDir("gphoto2_card");
  win_->showView(View::Capture);
  studio::CaptureView* cv = win_->captureView();
  cv->detect();
  waitCamera(cv, 60000);  // nothing plugged in here: detection finds none, and says so
  EXPECT_TRUE(cv->detectedSpecs().isEmpty() || !cv->messageText().isEmpty());

  QSignalSpy connected(cv, &studio::CaptureView::connectedChanged);
  cv->connectSpec(q("Directory Browse@disk:" + card.string()));
  ASSERT_TRUE(connected.wait(20000)) << cv->messageText().toStdString();
  // Dropped onto the "card" after connecting: the listing must see it.
  const auto bytes = writePhoto(card / "DSC_0042.jpg", strokePhoto(2));
  cv->captureOne();
  waitCamera(cv);
  EXPECT_TRUE(cv->messageText().contains("does not support capture")) << cv->messageText().toStdString();
  EXPECT_TRUE(cv->connected());
  cv->listCard();
  waitCamera(cv);
  ASSERT_EQ(cv->cardFiles(), 1) << cv->messageText().toStdString();
  QSignalSpy stored(cv, &studio::CaptureView::photoStored);
  cv->downloadAll();
  ASSERT_TRUE(stored.wait(20000)) << cv->messageText().toStdString();
  const auto caps = captures();
  ASSERT_EQ(caps.size(), 1u);
  EXPECT_EQ(caps[0].bytes, bytes) << "downloaded byte for byte";
  EXPECT_EQ(caps[0].source, "gphoto2");
  EXPECT_EQ(caps[0].camera_model, "Directory Browse");
  EXPECT_EQ(caps[0].original_name, "DSC_0042.jpg");
  test::saveShot(win_.get(), "studio-capture-gphoto2");
}

// The whole path on the fake camera: a new library, a sheet photographed while live view
// runs, its strokes proposed as masks, one dropped, the rest accepted and extracted in
// Annotate. The exemplars are what the CLI path (rb-capture import + split) makes of the
// same photo.
TEST_F(StudioViews, SheetFromTheFakeCameraIsSplitAcceptedAndExtractedLikeTheCli) {
  newLibrary("views_split");
  const fs::path dir = freshDir("fake_sheet");
  cv::Mat sheet(600, 900, CV_8UC3, cv::Scalar(226, 234, 240));
  cv::line(sheet, {80, 120}, {360, 150}, cv::Scalar(120, 60, 25), 22, cv::LINE_AA);
  cv::line(sheet, {520, 100}, {800, 180}, cv::Scalar(120, 60, 25), 22, cv::LINE_AA);
  cv::ellipse(sheet, {450, 430}, {200, 70}, 0, 200, 340, cv::Scalar(120, 60, 25), 22, cv::LINE_AA);
  const fs::path photo = dir / "SHEET_001.png";
  writePhoto(photo, sheet);

  win_->showView(View::Capture);
  studio::CaptureView* cv = win_->captureView();
  QSignalSpy connected(cv, &studio::CaptureView::connectedChanged);
  cv->connectSpec(q("fake:" + dir.string()));
  ASSERT_TRUE(connected.wait(10000)) << cv->messageText().toStdString();
  cv->setLiveView(true);
  ASSERT_TRUE(QTest::qWaitFor([&] { return cv->liveFrames() >= 2; }, 10000));
  QSignalSpy stored(cv, &studio::CaptureView::photoStored);
  cv->captureOne();
  ASSERT_TRUE(stored.wait(20000)) << cv->messageText().toStdString();
  cv->setLiveView(false);
  waitCamera(cv);

  win_->showView(View::Split);
  studio::SplitView* sv = win_->splitView();
  ASSERT_EQ(sv->filmstrip()->count(), 1);
  sv->setPrefix("sheet");
  sv->setRole("shape");
  QSignalSpy analysed(sv, &studio::SplitView::analysed);
  sv->filmstrip()->setCurrentRow(0);
  ASSERT_TRUE(analysed.wait(30000)) << sv->statusText().toStdString();
  const auto& props = sv->canvas()->proposals();
  ASSERT_EQ(props.size(), 3u) << sv->statusText().toStdString();
  // Drop the second by clicking on its mask.
  int drop = -1;
  for (int i = 0; i < 3; ++i)
    if (props[i].region.contains({660, 140})) drop = i;
  ASSERT_GE(drop, 0);
  const QPoint at = sv->canvas()->toWidget({660.f, 140.f}).toPoint();
  QTest::mouseClick(sv->canvas(), Qt::LeftButton, Qt::NoModifier, at);
  ASSERT_TRUE(sv->canvas()->proposals()[drop].dropped);
  test::saveShot(win_.get(), "studio-split");
  QSignalSpy accepted(sv, &studio::SplitView::accepted);
  sv->accept();
  ASSERT_TRUE(accepted.wait(30000)) << sv->statusText().toStdString();
  const auto ids = accepted.front().at(0).value<std::vector<std::int64_t>>();
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(win_->currentView(), View::Annotate);
  ASSERT_TRUE(win_->current().has_value());
  EXPECT_EQ(win_->current()->id, ids[0]);

  // The CLI path on the same photo: import, split.
  const fs::path cli_file = test::tempLibraryPath("views_split_cli");
  std::vector<db::Exemplar> cli;
  {
    db::Library lib = db::Library::create(cli_file);
    db::Medium m;
    m.name = "oil";
    const std::int64_t mid = lib.addMedium(m);
    const auto o = capture::importFile(lib, mid, photo);
    ASSERT_TRUE(o.capture_id.has_value()) << o.message;
    const auto r = capture::splitCapture(lib, *o.capture_id, db::Role::Shape, "sheet");
    for (auto id : r.exemplar_ids) cli.push_back(lib.exemplar(id));
  }
  ASSERT_EQ(cli.size(), 3u);
  std::vector<db::Exemplar> mine;
  {
    const db::Library lib = db::Library::open(file_, db::OpenMode::ReadOnly);
    for (auto id : ids) mine.push_back(lib.exemplar(id));
  }
  std::vector<db::Exemplar> cli_kept;
  for (int i = 0; i < 3; ++i)
    if (i != drop) cli_kept.push_back(cli[i]);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(mine[i].name, cli_kept[i].name);
    EXPECT_EQ(mine[i].role, db::Role::Shape);
    EXPECT_EQ(mine[i].annotation.region, cli_kept[i].annotation.region) << mine[i].name;
    ASSERT_EQ(mine[i].annotation.mask.size(), cli_kept[i].annotation.mask.size()) << mine[i].name;
    EXPECT_EQ(cv::countNonZero(mine[i].annotation.mask != cli_kept[i].annotation.mask), 0) << mine[i].name;
  }

  // Extract each in Annotate with a suggested spine.
  for (auto id : ids) {
    ASSERT_TRUE(win_->selectExemplar(id));
    ASSERT_TRUE(test::waitIdle(*win_));
    win_->suggestSpine();
    ASSERT_GE(win_->marks().spine.size(), 2u) << win_->lastMessage().toStdString();
    QSignalSpy done(win_.get(), &StudioWindow::extractionFinished);
    win_->extract();
    ASSERT_TRUE(done.wait(60000));
    EXPECT_TRUE(done.front().at(0).toBool()) << win_->lastMessage().toStdString();
  }
  const db::Library lib = db::Library::open(file_, db::OpenMode::ReadOnly);
  const db::MediumStats st = lib.stats(lib.findMedium("oil")->id);
  EXPECT_EQ(st.shape.extracted + st.shape.suspect, 2);
  test::saveShot(win_.get(), "studio-annotate-after-split");
}

namespace {
/// Light falling off towards the corners, as a lens and a lamp give it (1 at the centre).
void vignette(cv::Mat& img) {
  const double cx = img.cols / 2.0, cy = img.rows / 2.0, r2 = cx * cx + cy * cy;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const double g = 1.0 - 0.3 * ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2;
      auto& p = img.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uchar>(p[c] * g);
    }
}
}  // namespace

// Calibrate from a white frame and a marker frame taken with the fake camera; the stored
// calibration is recorded with the next capture.
TEST_F(StudioViews, CalibrationFromAWhiteAndAMarkerFrameIsUsedOnTheNextCapture) {
  newLibrary("views_calibrate");
  const fs::path dir = freshDir("fake_calibrate");
  const cv::Size size(900, 1100);
  cv::Mat white(size, CV_8UC3, cv::Scalar(222, 232, 240));  // slightly warm paper: gains differ
  vignette(white);
  writePhoto(dir / "1_white.png", white);
  const capture::SheetLayout layout;
  const cv::Mat sheet = capture::renderMarkerSheet(layout, 3.0);
  const cv::Matx33d H(0.95, 0.03, 100, -0.02, 0.97, 60, 1e-5, 2e-5, 1);
  cv::Mat markers;
  cv::warpPerspective(sheet, markers, cv::Mat(H), size, cv::INTER_AREA, cv::BORDER_CONSTANT, cv::Scalar(40, 45, 50));
  vignette(markers);
  writePhoto(dir / "2_markers.png", markers);
  cv::Mat strokes = white.clone();
  cv::line(strokes, {200, 300}, {700, 360}, cv::Scalar(110, 50, 20), 20, cv::LINE_AA);
  writePhoto(dir / "3_sheet.png", strokes);

  win_->showView(View::Capture);
  studio::CaptureView* cv = win_->captureView();
  QSignalSpy connected(cv, &studio::CaptureView::connectedChanged);
  cv->connectSpec(q("fake:" + dir.string()));
  ASSERT_TRUE(connected.wait(10000)) << cv->messageText().toStdString();
  cv->startSeries(2, 0.0);
  ASSERT_TRUE(QTest::qWaitFor([&] { return !cv->seriesRunning() && !cv->busy(); }, 30000)) << cv->messageText().toStdString();
  ASSERT_EQ(cv->stored().size(), 2u) << cv->messageText().toStdString();

  win_->showView(View::Calibrate);
  studio::CalibrateView* cal = win_->calibrateView();
  cal->setWhite(cv->stored()[0]);
  cal->setMarkers(cv->stored()[1]);
  QSignalSpy computed(cal, &studio::CalibrateView::computed);
  cal->compute();
  ASSERT_TRUE(computed.wait(60000));
  ASSERT_TRUE(computed.front().at(0).toBool()) << cal->figuresText().toStdString();
  EXPECT_TRUE(cal->figuresText().contains("4 markers found")) << cal->figuresText().toStdString();
  EXPECT_TRUE(cal->figuresText().contains("Flat field gain")) << cal->figuresText().toStdString();
  ASSERT_FALSE(cal->after().isNull());
  QTest::qWait(50);
  test::saveShot(win_.get(), "studio-calibrate");
  const auto id = cal->store();
  ASSERT_TRUE(id.has_value()) << cal->figuresText().toStdString();
  EXPECT_EQ(cv->calibration(), id);

  // The next photo is stored with it.
  win_->showView(View::Capture);
  QSignalSpy stored(cv, &studio::CaptureView::photoStored);
  cv->captureOne();
  ASSERT_TRUE(stored.wait(20000)) << cv->messageText().toStdString();
  const db::Library lib = db::Library::open(file_, db::OpenMode::ReadOnly);
  const db::Capture next = lib.capture(stored.front().at(0).value<std::int64_t>(), false);
  EXPECT_EQ(next.original_name, "3_sheet.png");
  EXPECT_EQ(next.calibration_id, id);
  const db::Calibration c = lib.calibration(*id);
  EXPECT_TRUE(c.homography.has_value());
  EXPECT_FALSE(c.flat_field.empty());
  EXPECT_NE(c.white_rgb[0], c.white_rgb[2]) << "warm paper: red and blue gains differ";
  EXPECT_TRUE(lib.capture(cv->stored()[0], false).calibration_id == std::nullopt) << "earlier photos unchanged";
}

// Batch: every exemplar extracted in the background, the failed one listed first and a
// double click from its exemplar; the same states and reasons as rb-annotate extract's code
// path on a copy of the library.
TEST_F(StudioViews, BatchExtractsAllListsTheFailedFirstAndOpensThem) {
  const test::SyntheticLibrary s = test::makeSyntheticLibrary("views_batch");
  {
    db::Library lib = db::Library::open(s.file);
    db::Annotation a = lib.exemplar(s.first).annotation;
    a.spine = s.true_spine;
    lib.updateAnnotation(s.first, a);
    a.spine = {{40, 35}, {140, 32}, {240, 36}, {360, 34}};  // along the paper above the stroke
    lib.updateAnnotation(s.second, a);
  }
  const fs::path cli_file = test::copyLibrary(s.file, "views_batch_cli");
  file_ = s.file;
  win_ = std::make_unique<StudioWindow>();
  win_->resize(1280, 820);
  win_->show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
  ASSERT_TRUE(win_->openLibrary(q(s.file)));
  win_->showView(View::Batch);
  studio::BatchView* bv = win_->batchView();
  QSignalSpy finished(bv, &studio::BatchView::finished);
  bv->extractAll();
  EXPECT_TRUE(bv->busy());
  ASSERT_TRUE(finished.wait(60000)) << bv->statusText().toStdString();
  EXPECT_EQ(finished.front().at(0).toInt(), 1);
  EXPECT_EQ(finished.front().at(2).toInt(), 1);
  QTreeWidget* r = bv->results();
  ASSERT_EQ(r->topLevelItemCount(), 2);
  EXPECT_EQ(r->topLevelItem(0)->text(0), "stroke-2");
  EXPECT_EQ(r->topLevelItem(0)->text(2), "failed");
  EXPECT_EQ(r->topLevelItem(1)->text(2), "extracted");
  EXPECT_EQ(bv->progress()->value(), 2);
  test::saveShot(win_.get(), "studio-batch");

  // The CLI's code path on the copy: the same states and reasons.
  db::Library cli = db::Library::open(cli_file);
  const annotate::ExtractionReport rep = annotate::extractLibrary(cli);
  const db::Library mine = db::Library::open(s.file, db::OpenMode::ReadOnly);
  for (const auto& o : rep.outcomes) {
    const db::Exemplar a = mine.exemplar(o.id), b = cli.exemplar(o.id);
    EXPECT_EQ(a.state, b.state) << o.name;
    EXPECT_EQ(a.failure_reason, b.failure_reason) << o.name;
    EXPECT_EQ(mine.derived(o.id).size(), cli.derived(o.id).size()) << o.name;
  }
  EXPECT_EQ(r->topLevelItem(0)->text(3), QString::fromStdString(cli.exemplar(s.second).failure_reason));

  emit r->itemActivated(r->topLevelItem(0), 0);
  EXPECT_EQ(win_->currentView(), View::Annotate);
  ASSERT_TRUE(win_->current().has_value());
  EXPECT_EQ(win_->current()->id, s.second);
  EXPECT_EQ(win_->current()->state, db::ExemplarState::Failed);
}

// Batch cancelled with the Cancel button after the first exemplar: it stops before the end,
// each exemplar is either extracted (its derived records stored) or left exactly as it was
// (annotated, no derived records), the list says which, and the library passes its check.
TEST_F(StudioViews, BatchCancelStopsBetweenExemplarsAndLeavesTheRestAsTheyWere) {
  const test::SyntheticLibrary s = test::makeSyntheticLibrary("views_batch_cancel");
  constexpr int kCount = 16;  // the worker runs on while the GUI sees the first: room to stop before the end
  {
    db::Library lib = db::Library::open(s.file);
    db::Exemplar e = lib.exemplar(s.first);
    e.annotation.spine = s.true_spine;
    lib.updateAnnotation(s.first, e.annotation);
    lib.deleteExemplar(s.second);
    for (int i = 2; i <= kCount; ++i) {
      e.id = 0;
      e.name = "stroke-" + std::to_string(i);
      lib.addExemplar(e);
    }
  }
  file_ = s.file;
  win_ = std::make_unique<StudioWindow>();
  win_->resize(1280, 820);
  win_->show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
  ASSERT_TRUE(win_->openLibrary(q(s.file)));
  win_->showView(View::Batch);
  studio::BatchView* bv = win_->batchView();
  auto* cancel = bv->findChild<QPushButton*>("cancelBatch");
  ASSERT_NE(cancel, nullptr) << "no Cancel button in the Batch view";
  EXPECT_FALSE(cancel->isEnabled()) << "nothing to cancel yet";
  QSignalSpy finished(bv, &studio::BatchView::finished);
  QSignalSpy one(bv, &studio::BatchView::exemplarFinished);
  QTest::mouseClick(bv->findChild<QPushButton*>("extractAll"), Qt::LeftButton);
  ASSERT_TRUE(bv->busy());
  ASSERT_TRUE(one.wait(60000)) << bv->statusText().toStdString();
  ASSERT_TRUE(cancel->isEnabled());
  QTest::mouseClick(cancel, Qt::LeftButton);
  EXPECT_FALSE(cancel->isEnabled());
  ASSERT_TRUE(finished.wait(60000)) << bv->statusText().toStdString();
  EXPECT_FALSE(bv->busy());
  const int done = finished.front().at(0).toInt() + finished.front().at(1).toInt() + finished.front().at(2).toInt();
  EXPECT_GE(done, 1);
  EXPECT_LT(done, kCount) << "the batch ran to the end despite Cancel";
  EXPECT_EQ(bv->notDone(), kCount - done);
  EXPECT_EQ(finished.front().at(2).toInt(), 0) << bv->statusText().toStdString();
  EXPECT_TRUE(bv->statusText().contains("Cancelled")) << bv->statusText().toStdString();
  EXPECT_TRUE(win_->lastMessage().contains("not extracted")) << win_->lastMessage().toStdString();
  test::saveShot(win_.get(), "studio-batch-cancelled");

  // The list and the library agree, row by row.
  QTreeWidget* r = bv->results();
  ASSERT_EQ(r->topLevelItemCount(), kCount);
  const db::Library lib = db::Library::open(s.file, db::OpenMode::ReadOnly);
  int stored = 0, untouched = 0;
  for (int i = 0; i < kCount; ++i) {
    const QTreeWidgetItem* it = r->topLevelItem(i);
    const db::Exemplar e = lib.exemplar(it->data(0, Qt::UserRole).toLongLong());
    const auto derived = lib.derived(e.id);
    if (it->text(2) == "not extracted") {
      ++untouched;
      EXPECT_EQ(e.state, db::ExemplarState::Annotated) << e.name;
      EXPECT_TRUE(derived.empty()) << e.name;
      EXPECT_GE(i, done) << "not-extracted rows come after the done ones";
    } else {
      ++stored;
      EXPECT_TRUE(e.state == db::ExemplarState::Extracted || e.state == db::ExemplarState::Suspect) << e.name;
      EXPECT_FALSE(derived.empty()) << e.name;
    }
  }
  EXPECT_EQ(stored, done);
  EXPECT_EQ(untouched, kCount - done);
  const auto problems = lib.check();
  EXPECT_TRUE(problems.empty()) << problems.front();

  // A second run does the rest.
  finished.clear();
  bv->extractAll();
  ASSERT_TRUE(finished.wait(120000)) << bv->statusText().toStdString();
  EXPECT_EQ(finished.front().at(0).toInt() + finished.front().at(1).toInt(), kCount);
  EXPECT_EQ(bv->notDone(), 0);
}

namespace {
/// Widget px of the proposal's deepest mask pixel (the middle of its widest part).
QPoint insideMask(const studio::SplitCanvas* c, const studio::Proposal& p) {
  cv::Mat dist;
  cv::distanceTransform(p.mask, dist, cv::DIST_L2, 3);
  cv::Point at;
  cv::minMaxLoc(dist, nullptr, nullptr, nullptr, &at);
  return c->toWidget(cv::Point2f(p.region.x + at.x + 0.5f, p.region.y + at.y + 0.5f)).toPoint();
}
int components(const cv::Mat& mask) {
  cv::Mat labels;
  return cv::connectedComponents(mask, labels, 8) - 1;
}
int proposalNamed(const std::vector<studio::Proposal>& ps, const std::string& name) {
  for (int i = 0; i < int(ps.size()); ++i)
    if (ps[i].name == name) return i;
  return -1;
}
}  // namespace

// Split: a proposal made of two marks is split into them, two strokes are merged into one
// exemplar (the union of their masks), one piece gets its own role, all by mouse (Ctrl+click
// to select, the buttons); Accept stores exactly what was shown, in one transaction.
TEST_F(StudioViews, SplitMergesAndSplitsProposalsAndSetsARolePerProposal) {
  file_ = test::tempLibraryPath("views_split_edit");
  const fs::path dir = freshDir("split_edit");
  cv::Mat sheet(600, 900, CV_8UC3, cv::Scalar(226, 234, 240));
  const cv::Scalar ink(120, 60, 25);
  cv::line(sheet, {80, 120}, {220, 135}, ink, 22, cv::LINE_AA);  // one stroke broken by a dry gap
  cv::line(sheet, {250, 138}, {360, 150}, ink, 22, cv::LINE_AA);
  cv::line(sheet, {520, 100}, {800, 180}, ink, 22, cv::LINE_AA);
  cv::ellipse(sheet, {450, 430}, {200, 70}, 0, 200, 340, ink, 22, cv::LINE_AA);
  const fs::path photo = dir / "SHEET_EDIT.png";
  writePhoto(photo, sheet);
  {
    db::Library lib = db::Library::create(file_);
    db::Medium m;
    m.name = "oil";
    const auto o = capture::importFile(lib, lib.addMedium(m), photo);
    ASSERT_TRUE(o.capture_id.has_value()) << o.message;
  }
  win_ = std::make_unique<StudioWindow>();
  win_->resize(1280, 820);
  win_->show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
  ASSERT_TRUE(win_->openLibrary(q(file_)));
  win_->showView(View::Split);
  studio::SplitView* sv = win_->splitView();
  studio::SplitCanvas* c = sv->canvas();
  ASSERT_EQ(sv->filmstrip()->count(), 1);
  sv->setPrefix("sheet");
  sv->setRole("shape");
  QSignalSpy analysed(sv, &studio::SplitView::analysed);
  sv->filmstrip()->setCurrentRow(0);
  ASSERT_TRUE(analysed.wait(30000)) << sv->statusText().toStdString();
  ASSERT_EQ(c->proposals().size(), 3u) << sv->statusText().toStdString();
  auto at = [&](cv::Point p) {
    for (int i = 0; i < int(c->proposals().size()); ++i) {
      const auto& pr = c->proposals()[i];
      if (pr.region.contains(p) && pr.mask.at<uchar>(p - pr.region.tl())) return i;
    }
    return -1;
  };
  const int a = at({150, 128}), b = at({660, 140}), e = at({450, 360});
  ASSERT_TRUE(a >= 0 && b >= 0 && e >= 0 && a != b && b != e && a != e);
  const studio::Proposal A = c->proposals()[a], B = c->proposals()[b], E = c->proposals()[e];
  ASSERT_GE(A.region.br().x, 360) << "the split took the broken stroke as one: what this test splits";
  auto* merge = sv->findChild<QPushButton*>("splitMerge");
  auto* split = sv->findChild<QPushButton*>("splitPieces");
  ASSERT_TRUE(merge && split);
  EXPECT_FALSE(merge->isEnabled());
  EXPECT_FALSE(split->isEnabled());

  // Split the broken stroke into its two marks.
  QTest::mouseClick(c, Qt::LeftButton, Qt::ControlModifier, insideMask(c, A));
  ASSERT_EQ(c->selected(), std::vector<int>{a});
  EXPECT_FALSE(c->proposals()[a].dropped) << "Ctrl+click selects, it does not drop";
  ASSERT_TRUE(split->isEnabled());
  QTest::mouseClick(split, Qt::LeftButton);
  ASSERT_EQ(c->proposals().size(), 4u) << sv->statusText().toStdString();
  const int a1 = proposalNamed(c->proposals(), A.name + "a"), a2 = proposalNamed(c->proposals(), A.name + "b");
  ASSERT_TRUE(a1 >= 0 && a2 >= 0);
  const studio::Proposal A1 = c->proposals()[a1], A2 = c->proposals()[a2];
  EXPECT_EQ(components(A1.mask), 1);
  EXPECT_EQ(components(A2.mask), 1);
  // The two marks, without the span over the gap: no pixel in both, none outside A's mask.
  const int n1 = cv::countNonZero(A1.mask), n2 = cv::countNonZero(A2.mask), na = cv::countNonZero(A.mask);
  EXPECT_LE(n1 + n2, na);
  EXPECT_GT(n1 + n2, 0.9 * na);
  EXPECT_GT(std::min(n1, n2), 0.35 * na) << "two pieces of about the stroke's halves";
  cv::Mat u = cv::Mat::zeros(A.region.size(), CV_8UC1);
  for (const auto* piece : {&A1, &A2}) {
    ASSERT_TRUE((piece->region & A.region) == piece->region);
    cv::Mat dst = u(piece->region - A.region.tl());
    cv::add(dst, piece->mask / 255, dst);
  }
  EXPECT_EQ(cv::countNonZero(u > 1), 0) << "the pieces overlap";
  EXPECT_EQ(cv::countNonZero(u & ~A.mask), 0) << "a piece outside the stroke's mask";
  const cv::Rect& left = A1.region.x < A2.region.x ? A1.region : A2.region;
  const cv::Rect& right = A1.region.x < A2.region.x ? A2.region : A1.region;
  EXPECT_LT(left.br().x, 260) << "the left piece's box stops near the gap";
  EXPECT_GT(right.x, 210) << "the right piece's box starts near the gap";

  // Merge the straight stroke and the arc.
  QTest::mouseClick(c, Qt::LeftButton, Qt::ControlModifier, insideMask(c, B));
  QTest::mouseClick(c, Qt::LeftButton, Qt::ControlModifier, insideMask(c, E));
  ASSERT_EQ(c->selected().size(), 2u);
  ASSERT_TRUE(merge->isEnabled());
  QTest::mouseClick(merge, Qt::LeftButton);
  ASSERT_EQ(c->proposals().size(), 3u);
  const int m = proposalNamed(c->proposals(), B.name);
  ASSERT_GE(m, 0);
  EXPECT_EQ(proposalNamed(c->proposals(), E.name), -1);
  const studio::Proposal M = c->proposals()[m];
  EXPECT_EQ(M.region, B.region | E.region);
  EXPECT_EQ(cv::countNonZero(M.mask), cv::countNonZero(B.mask) + cv::countNonZero(E.mask));
  EXPECT_EQ(cv::countNonZero(M.mask(B.region - M.region.tl()) != B.mask & B.mask), 0) << "B's mask inside the union";
  EXPECT_EQ(cv::countNonZero(M.mask(E.region - M.region.tl()) != E.mask & E.mask), 0) << "E's mask inside the union";

  // The right piece of the broken stroke is the after photo of a smear pair.
  QTest::mouseClick(c, Qt::LeftButton, Qt::ControlModifier, insideMask(c, c->proposals()[proposalNamed(c->proposals(), A2.name)]));
  auto* role = sv->findChild<QComboBox*>("splitProposalRole");
  ASSERT_TRUE(role && role->isEnabled());
  role->setCurrentText("smear");
  emit role->activated(role->currentIndex());
  ASSERT_EQ(c->proposals()[proposalNamed(c->proposals(), A2.name)].role, db::Role::Smear);
  QTest::qWait(50);
  const std::string shot = test::saveShot(sv, "studio-split-merge");

  QSignalSpy accepted(sv, &studio::SplitView::accepted);
  sv->accept();
  ASSERT_TRUE(accepted.wait(30000)) << sv->statusText().toStdString();
  const auto ids = accepted.front().at(0).value<std::vector<std::int64_t>>();
  ASSERT_EQ(ids.size(), 3u) << sv->statusText().toStdString();
  const db::Library lib = db::Library::open(file_, db::OpenMode::ReadOnly);
  const auto all = lib.exemplars(lib.findMedium("oil")->id);
  ASSERT_EQ(all.size(), 3u) << "the split's own exemplars of the merged and split proposals are gone";
  std::map<std::string, db::Exemplar> byName;
  for (const auto& x : all) byName[x.name] = x;
  ASSERT_TRUE(byName.count(A1.name) && byName.count(A2.name) && byName.count(M.name));
  EXPECT_EQ(byName[A1.name].role, db::Role::Shape);
  EXPECT_EQ(byName[A2.name].role, db::Role::Smear);
  EXPECT_EQ(byName[M.name].role, db::Role::Shape);
  EXPECT_EQ(byName[M.name].annotation.region, M.region);
  EXPECT_EQ(cv::countNonZero(byName[M.name].annotation.mask != M.mask), 0);
  EXPECT_EQ(cv::countNonZero(byName[A2.name].annotation.mask != A2.mask), 0);
  EXPECT_NE(byName[M.name].annotation.extra_json.find("merged"), std::string::npos) << byName[M.name].annotation.extra_json;
  EXPECT_NE(byName[A1.name].annotation.extra_json.find("\"split\""), std::string::npos);
  EXPECT_TRUE(lib.check().empty());
}

// Opening a library fills the filmstrip of the view in front only; another view's is filled
// when it is shown, and its thumbnails come from the photos already decoded (by SHA-256):
// the four filmstrips of one medium decode each photo once.
TEST_F(StudioViews, FilmstripsFillWhenShownAndDecodeEachPhotoOnce) {
  file_ = test::tempLibraryPath("views_filmstrips");
  const fs::path dir = freshDir("filmstrips");
  {
    db::Library lib = db::Library::create(file_);
    db::Medium m;
    m.name = "oil";
    const std::int64_t mid = lib.addMedium(m);
    for (int i = 0; i < 3; ++i) {
      const fs::path f = dir / ("strip_" + std::to_string(i) + ".png");
      writePhoto(f, strokePhoto(i + 7, {260 + 10 * i, 200}));  // distinct bytes: distinct SHA-256
      ASSERT_TRUE(capture::importFile(lib, mid, f).capture_id.has_value());
    }
  }
  win_ = std::make_unique<StudioWindow>();
  win_->resize(1280, 820);
  win_->show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(win_.get()));
  win_->showView(View::Import);
  const int before = studio::Filmstrip::thumbnailsDecoded();
  ASSERT_TRUE(win_->openLibrary(q(file_)));
  ASSERT_EQ(win_->currentView(), View::Import);
  EXPECT_EQ(win_->importView()->filmstrip()->count(), 3);
  EXPECT_EQ(win_->splitView()->filmstrip()->count(), 0) << "a view behind another tab is filled when shown";
  EXPECT_EQ(win_->calibrateView()->filmstrip()->count(), 0);
  ASSERT_TRUE(QTest::qWaitFor([&] { return !win_->importView()->thumbnailsLoading(); }, 20000));
  EXPECT_EQ(studio::Filmstrip::thumbnailsDecoded() - before, 3);

  for (View v : {View::Split, View::Calibrate, View::Capture}) {
    win_->showView(v);
    QTest::qWait(200);
  }
  QListWidget* split = win_->splitView()->filmstrip();
  ASSERT_EQ(split->count(), 3);
  EXPECT_EQ(win_->calibrateView()->filmstrip()->count(), 3);
  for (int i = 0; i < split->count(); ++i) EXPECT_FALSE(split->item(i)->icon().isNull()) << i;
  EXPECT_EQ(studio::Filmstrip::thumbnailsDecoded() - before, 3) << "the other filmstrips decoded the photos again";

  // A photo imported later is listed in every view (each filled again when shown).
  const fs::path extra = dir / "strip_extra.png";
  writePhoto(extra, strokePhoto(1, {300, 220}));
  win_->showView(View::Import);
  dropOn(win_->importView(), {QUrl::fromLocalFile(q(extra))});
  ASSERT_TRUE(QTest::qWaitFor([&] { return !win_->importView()->busy(); }, 20000));
  ASSERT_TRUE(QTest::qWaitFor([&] { return win_->importView()->filmstrip()->count() == 4; }, 5000));
  win_->showView(View::Split);
  EXPECT_EQ(split->count(), 4);
}
