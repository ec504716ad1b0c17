// GoogleTest main for the studio tests: one QApplication for all of them. ctest sets
// QT_QPA_PLATFORM=offscreen; set here too so the binary runs without a display by hand.
// Settings (recent libraries) go to the build tree, never the user's, in a folder of this
// process's own: ctest runs each test in its own process, two at a time, and a shared
// settings file let one test's recent list land in another's.
#include <QApplication>
#include <QSettings>

#include <gtest/gtest.h>

int main(int argc, char** argv) {
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  QCoreApplication::setOrganizationName(QStringLiteral("RealBrushTests"));
  QCoreApplication::setApplicationName(QStringLiteral("studio-tests"));
  QSettings::setDefaultFormat(QSettings::IniFormat);
  QSettings::setPath(QSettings::IniFormat, QSettings::UserScope,
                     QStringLiteral(REALBRUSH_STUDIO_TMP_DIR "/settings/%1").arg(QCoreApplication::applicationPid()));
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
