// GoogleTest main for the app tests: one QApplication for all of them. ctest sets
// QT_QPA_PLATFORM=offscreen; set here too so the binary runs without a display by hand.
// Settings and autosaves go to a fresh folder per run (never the user's), and every test
// starts from no settings.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <QApplication>
#include <QSettings>
#include <QTimer>

#include <gtest/gtest.h>
#include <unistd.h>

namespace {
class FreshSettings : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo&) override { QSettings().clear(); }
  // A dialog answer a test set up but never used must not answer the next test's dialog.
  void OnTestEnd(const ::testing::TestInfo&) override {
    for (QTimer* t : qApp->findChildren<QTimer*>("rb-answer-dialog", Qt::FindDirectChildrenOnly)) delete t;
  }
};
}  // namespace

int main(int argc, char** argv) {
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
  const std::filesystem::path home =
      std::filesystem::temp_directory_path() / ("rb-paint-app-test-home-" + std::to_string(::getpid()));
  std::filesystem::remove_all(home);
  std::filesystem::create_directories(home / "config");
  std::filesystem::create_directories(home / "data");
  qputenv("XDG_CONFIG_HOME", QByteArray::fromStdString((home / "config").string()));
  qputenv("XDG_DATA_HOME", QByteArray::fromStdString((home / "data").string()));
  QApplication app(argc, argv);
  QApplication::setOrganizationName("RealBrush");
  QApplication::setApplicationName("rb-paint-app-test");
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new FreshSettings);
  const int rc = RUN_ALL_TESTS();
  std::filesystem::remove_all(home);
  return rc;
}
