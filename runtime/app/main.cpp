// rb-paint-app: paint with photographed media (RealBrush) using the mouse or a tablet.
#include <cstdio>
#include <optional>

#include <QApplication>
#include <QCommandLineParser>
#include <QRegularExpression>
#include <QStringList>

#include "realbrush/app/main_window.hpp"

using realbrush::app::Background;
using realbrush::app::MainWindow;

namespace {

std::optional<cv::Size> parseSize(const QString& text) {
  static const QRegularExpression re(QStringLiteral("^(\\d{1,5})[xX](\\d{1,5})$"));
  const auto m = re.match(text.trimmed());
  if (!m.hasMatch()) return std::nullopt;
  const int w = m.captured(1).toInt(), h = m.captured(2).toInt();
  if (w < 1 || h < 1 || w > 16384 || h > 16384) return std::nullopt;
  return cv::Size(w, h);
}

}  // namespace

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("rb-paint-app"));
  QApplication::setApplicationVersion(QStringLiteral("0.1"));

  QCommandLineParser parser;
  parser.setApplicationDescription(QStringLiteral(
      "Paint with photographed real media (RealBrush). Drag with the mouse or a tablet pen; the\n"
      "stroke is synthesized from the library's exemplars when the pen lifts. Paint strokes smear\n"
      "into wet paint they cross (media with smear exemplars); the Smudge tool is a finger.\n"
      "File > Save session writes an rb-paint stroke script: `rb-paint SCRIPT --library LIBRARY\n"
      "-o OUT.png` re-renders the same picture. File > Export PNG saves the picture."));
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument(QStringLiteral("library"),
                               QStringLiteral("Media library to paint with (.rblib with extracted exemplars); "
                                              "File > Open library also opens one."),
                               QStringLiteral("[LIBRARY]"));
  QCommandLineOption size_opt(QStringLiteral("size"), QStringLiteral("Canvas size in px, 1..16384 each (default 800x600)."),
                              QStringLiteral("WxH"), QStringLiteral("800x600"));
  QCommandLineOption bg_opt(QStringLiteral("background"),
                            QStringLiteral("Photograph to paint on, resized to the canvas; it counts as paint, so "
                                           "strokes smear into it and the finger smudges it."),
                            QStringLiteral("PHOTO"));
  QCommandLineOption session_opt(QStringLiteral("session"),
                                 QStringLiteral("rb-paint script to open once the library has loaded (its own "
                                                "canvas size and background replace --size/--background)."),
                                 QStringLiteral("SCRIPT"));
  parser.addOption(size_opt);
  parser.addOption(bg_opt);
  parser.addOption(session_opt);
  parser.process(app);

  const auto size = parseSize(parser.value(size_opt));
  if (!size) {
    std::fprintf(stderr, "rb-paint-app: --size %s: expected WxH with each side 1..16384, e.g. 1024x768\n",
                 qPrintable(parser.value(size_opt)));
    return 2;
  }
  if (parser.positionalArguments().size() > 1) {
    std::fprintf(stderr, "rb-paint-app: one library at most (got %lld arguments)\n",
                 static_cast<long long>(parser.positionalArguments().size()));
    return 2;
  }
  Background bg;
  if (parser.isSet(bg_opt)) bg.photo = parser.value(bg_opt).toStdString();

  std::optional<MainWindow> window;
  try {
    window.emplace(*size, bg);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rb-paint-app: %s\n", e.what());
    return 1;
  }
  window->show();
  if (!parser.positionalArguments().isEmpty()) {
    if (parser.isSet(session_opt)) window->openSessionAfterLoad(parser.value(session_opt));
    window->openLibrary(parser.positionalArguments().front());
  } else if (parser.isSet(session_opt)) {
    window->openSession(parser.value(session_opt));  // says that a library is needed first
  }
  return app.exec();
}
