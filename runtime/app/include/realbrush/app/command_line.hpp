// rb-paint-app's command line. Qt's QGuiApplication takes some options out of argv before the
// program sees them (-session / --session NAME for X11 session management, -style, -display,
// -platform, ...), so `--session FILE`, the option this app documented first, vanished.
// The script option is `--open SCRIPT` (a name Qt does not own); `--session FILE` and
// `--session=FILE` still work: protectFromQt rewrites them before QApplication sees argv.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <QString>
#include <QStringList>

#include <opencv2/core/types.hpp>

class QCoreApplication;

namespace realbrush::app {

/// argv with `--session FILE` and `--session=FILE` turned into `--open=FILE` (Qt's own
/// single-dash `-session ID`, which an X session manager passes, is left to Qt).
std::vector<std::string> protectFromQt(int argc, char** argv);

struct CommandLine {
  QString library;      ///< empty: none given
  cv::Size size{800, 600};
  QString background;   ///< photo, empty: paper
  QString session;      ///< script to open, empty: none
  QString error;        ///< non-empty: print it and exit with 2
};

/// Parses the application's arguments (--help and --version print and exit, as
/// QCommandLineParser::process does).
CommandLine parseCommandLine(const QCoreApplication& app);

/// "WxH" with each side 1..16384.
std::optional<cv::Size> parseSize(const QString& text);

}  // namespace realbrush::app
