#include "realbrush/app/command_line.hpp"

#include <QCommandLineParser>
#include <QCoreApplication>
#include <QRegularExpression>

namespace realbrush::app {

std::vector<std::string> protectFromQt(int argc, char** argv) {
  std::vector<std::string> out;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") {  // the rest are positional
      for (; i < argc; ++i) out.emplace_back(argv[i]);
      break;
    }
    if (a == "--session" && i + 1 < argc) {
      out.push_back("--open=" + std::string(argv[++i]));
    } else if (a.rfind("--session=", 0) == 0) {
      out.push_back("--open=" + a.substr(10));
    } else {
      out.push_back(a);
    }
  }
  return out;
}

std::optional<cv::Size> parseSize(const QString& text) {
  static const QRegularExpression re(QStringLiteral("^(\\d{1,5})[xX](\\d{1,5})$"));
  const auto m = re.match(text.trimmed());
  if (!m.hasMatch()) return std::nullopt;
  const int w = m.captured(1).toInt(), h = m.captured(2).toInt();
  if (w < 1 || h < 1 || w > 16384 || h > 16384) return std::nullopt;
  return cv::Size(w, h);
}

CommandLine parseCommandLine(const QCoreApplication& app) {
  QCommandLineParser parser;
  parser.setApplicationDescription(QStringLiteral(
      "Paint with photographed real media (RealBrush). Drag with the mouse or a tablet pen; the\n"
      "stroke is synthesized from the library's exemplars when the pen lifts. Paint strokes smear\n"
      "into wet paint they cross (media with smear exemplars); the Smudge tool is a finger.\n"
      "File > Save session writes an rb-paint stroke script: `rb-paint SCRIPT --library LIBRARY\n"
      "-o OUT.png` re-renders the same picture (its layers too). File > Export saves the picture as\n"
      "PNG (8 or 16 bit) or OpenRaster (.ora, every layer); File > New canvas sets size, paper, photo.\n"
      "The painting is autosaved; after a crash the next start offers to recover it."));
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument(QStringLiteral("library"),
                               QStringLiteral("Media library to paint with (.rblib with extracted exemplars); "
                                              "File > Open library also opens one. Default: the last one opened."),
                               QStringLiteral("[LIBRARY]"));
  QCommandLineOption size_opt(QStringLiteral("size"), QStringLiteral("Canvas size in px, 1..16384 each (default 800x600)."),
                              QStringLiteral("WxH"), QStringLiteral("800x600"));
  QCommandLineOption bg_opt(QStringLiteral("background"),
                            QStringLiteral("Photograph to paint on, resized to the canvas; it counts as paint, so "
                                           "strokes smear into it and the finger smudges it."),
                            QStringLiteral("PHOTO"));
  QCommandLineOption open_opt(QStringLiteral("open"),
                              QStringLiteral("rb-paint script to open once the library has loaded (its own canvas "
                                             "size and background replace --size/--background). Also spelled "
                                             "--session <SCRIPT> or --session=<SCRIPT>."),
                              QStringLiteral("SCRIPT"));
  parser.addOption(size_opt);
  parser.addOption(bg_opt);
  parser.addOption(open_opt);
  parser.process(app);

  CommandLine cl;
  const auto size = parseSize(parser.value(size_opt));
  if (!size) {
    cl.error = QStringLiteral("--size %1: expected WxH with each side 1..16384, e.g. 1024x768").arg(parser.value(size_opt));
    return cl;
  }
  cl.size = *size;
  if (parser.positionalArguments().size() > 1) {
    cl.error = QStringLiteral("one library at most (got %1 arguments)").arg(parser.positionalArguments().size());
    return cl;
  }
  if (!parser.positionalArguments().isEmpty()) cl.library = parser.positionalArguments().front();
  cl.background = parser.value(bg_opt);
  cl.session = parser.value(open_opt);
  return cl;
}

}  // namespace realbrush::app
