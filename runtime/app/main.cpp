// rb-paint-app: paint with photographed media (RealBrush) using the mouse or a tablet.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <QApplication>
#include <QFileInfo>

#include "realbrush/app/command_line.hpp"
#include "realbrush/app/main_window.hpp"

using namespace realbrush::app;

int main(int argc, char** argv) {
  // Options Qt would take out of argv (--session FILE) are renamed first (command_line.hpp).
  std::vector<std::string> args = protectFromQt(argc, argv);
  std::vector<char*> argp;
  for (std::string& a : args) argp.push_back(a.data());
  argp.push_back(nullptr);
  int n = static_cast<int>(args.size());
  QApplication app(n, argp.data());
  QApplication::setOrganizationName(QStringLiteral("RealBrush"));
  QApplication::setApplicationName(QStringLiteral("rb-paint-app"));
  QApplication::setApplicationVersion(QStringLiteral("0.2"));

  const CommandLine cl = parseCommandLine(app);
  if (!cl.error.isEmpty()) {
    std::fprintf(stderr, "rb-paint-app: %s\n", qPrintable(cl.error));
    return 2;
  }
  Background bg;
  if (!cl.background.isEmpty()) bg.photo = cl.background.toStdString();

  std::optional<MainWindow> window;
  try {
    window.emplace(cl.size, bg);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rb-paint-app: %s\n", e.what());
    return 1;
  }
  window->show();
  // A window that died last time (crash, kill) left an autosave: offer it before this one
  // starts autosaving.
  const bool recovering = cl.session.isEmpty() && window->offerRecovery();
  window->enableAutosave();
  QString library = cl.library;
  if (library.isEmpty() && recovering && QFileInfo::exists(window->recoveryLibrary())) library = window->recoveryLibrary();
  if (library.isEmpty()) library = MainWindow::lastLibrary();
  if (!library.isEmpty()) {
    if (!cl.session.isEmpty()) window->openSessionAfterLoad(cl.session);
    window->openLibrary(library);
  } else if (!cl.session.isEmpty()) {
    window->openSession(cl.session);  // says that a library is needed first
  }
  return app.exec();
}
