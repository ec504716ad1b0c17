// rb-paint-app's command line through a real QApplication, as main() builds it: Qt takes
// `--session NAME` (X11 session management) out of argv, so `--session FILE`, the spelling
// the README documented, reached the app as nothing. Both spellings and --open must arrive.
// Each test makes its own QApplication from the argv under test (one at a time).
#include <iostream>
#include <string>
#include <vector>

#include <QApplication>

#include <gtest/gtest.h>

#include "realbrush/app/command_line.hpp"

using realbrush::app::CommandLine;

namespace {

struct Parsed {
  CommandLine cl;
  QStringList seen;  // what Qt left of argv
};

Parsed run(std::vector<std::string> argv_in, bool protect = true) {
  std::vector<char*> raw;
  for (std::string& a : argv_in) raw.push_back(a.data());
  std::vector<std::string> args = protect ? realbrush::app::protectFromQt(static_cast<int>(raw.size()), raw.data()) : argv_in;
  std::vector<char*> argp;
  for (std::string& a : args) argp.push_back(a.data());
  argp.push_back(nullptr);
  int n = static_cast<int>(args.size());
  QApplication app(n, argp.data());
  Parsed p;
  p.seen = QCoreApplication::arguments();
  p.cl = realbrush::app::parseCommandLine(app);
  return p;
}

}  // namespace

TEST(AppCommandLine, SessionWithASpaceIsOpened) {
  const Parsed p = run({"rb-paint-app", "lib.rblib", "--session", "/tmp/my painting.json"});
  EXPECT_EQ(p.cl.session.toStdString(), "/tmp/my painting.json") << p.seen.join(" ").toStdString();
  EXPECT_EQ(p.cl.library.toStdString(), "lib.rblib");
}

TEST(AppCommandLine, SessionWithAnEqualsSignIsOpened) {
  const Parsed p = run({"rb-paint-app", "--session=/tmp/b.json", "lib.rblib"});
  EXPECT_EQ(p.cl.session.toStdString(), "/tmp/b.json");
  EXPECT_EQ(p.cl.library.toStdString(), "lib.rblib");
}

TEST(AppCommandLine, OpenBothSpellingsAndTheOtherOptions) {
  Parsed p = run({"rb-paint-app", "--open", "a.json", "--size", "640x480", "--background", "photo.jpg"});
  EXPECT_EQ(p.cl.session.toStdString(), "a.json");
  EXPECT_EQ(p.cl.size.width, 640);
  EXPECT_EQ(p.cl.size.height, 480);
  EXPECT_EQ(p.cl.background.toStdString(), "photo.jpg");
  EXPECT_TRUE(p.cl.library.isEmpty());
  p = run({"rb-paint-app", "--open=c.json"});
  EXPECT_EQ(p.cl.session.toStdString(), "c.json");
  p = run({"rb-paint-app", "--size", "0x5"});
  EXPECT_NE(p.cl.error.indexOf("--size 0x5: expected WxH"), -1) << p.cl.error.toStdString();
}

TEST(AppCommandLine, WhatQtDoesWithoutTheRewrite) {
  // Not an assertion on our code: shows why protectFromQt exists (Qt 6.4 takes the pair).
  const Parsed p = run({"rb-paint-app", "--session", "/tmp/x.json"}, false);
  std::cout << "[cli] Qt left of `rb-paint-app --session /tmp/x.json`: " << p.seen.join(" ").toStdString()
            << " (session option seen by the app: '" << p.cl.session.toStdString() << "')\n";
  EXPECT_TRUE(p.cl.error.isEmpty());
}

int main(int argc, char** argv) {
  if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
