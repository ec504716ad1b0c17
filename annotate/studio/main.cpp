// rb-annotate-studio: turn photographs of real media into exemplars by hand (RealBrush §4).
#include <cstdio>

#include <QApplication>
#include <QCommandLineParser>
#include <QFileInfo>

#include "realbrush/studio/studio_window.hpp"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("RealBrush"));
  QApplication::setApplicationName(QStringLiteral("rb-annotate-studio"));
  QApplication::setApplicationVersion(QStringLiteral("0.1"));

  QCommandLineParser parser;
  parser.setApplicationDescription(QStringLiteral(
      "The RealBrush studio: photographs of real media in, exemplars out. Views: Library (new,\n"
      "open, recent; its media), Import (photo files and folders, dropped or chosen), Capture (a\n"
      "tethered camera through libgphoto2, a webcam, or the fake camera: live view, capture, a\n"
      "timed series) and Annotate.\n\n"
      "Annotate: mark and extract a media library's exemplars by hand. Pick an exemplar on the\n"
      "left; draw its spine over the photo from the stroke's start to its end (pairs: the\n"
      "foreground and the background stroke's spine), drag points, reverse it or let \"Suggest\n"
      "spine\" find one in the mask; set the mask's lightness threshold; drag the region.\n"
      "Save marks writes the annotation; Extract saves and runs the same extraction as\n"
      "`rb-annotate extract` for that exemplar, then shows its overlay (or why it failed).\n"
      "Nothing is written to the library before Save or Extract."));
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument(QStringLiteral("library"),
                               QStringLiteral("Media library to open (.rblib); File > Open library also opens one. "
                                              "It is changed in place when you save or extract."),
                               QStringLiteral("[LIBRARY]"));
  parser.process(app);
  const QStringList args = parser.positionalArguments();
  if (args.size() > 1) {
    std::fprintf(stderr, "rb-annotate-studio: one library at most (got %lld arguments)\n",
                 static_cast<long long>(args.size()));
    return 2;
  }
  if (!args.isEmpty() && !QFileInfo::exists(args.front())) {
    std::fprintf(stderr, "rb-annotate-studio: %s: no such file\n", qPrintable(args.front()));
    return 2;
  }

  realbrush::studio::StudioWindow window;
  window.show();
  if (!args.isEmpty() && !window.openLibrary(args.front())) {
    std::fprintf(stderr, "rb-annotate-studio: %s\n", qPrintable(window.lastMessage()));
    return 1;
  }
  return app.exec();
}
