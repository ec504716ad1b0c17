// GoogleTest main for the studio tests: one QApplication for all of them. ctest sets
// QT_QPA_PLATFORM=offscreen; set here too so the binary runs without a display by hand.
#include <QApplication>

#include <gtest/gtest.h>

int main(int argc, char** argv) {
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
  QApplication app(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
