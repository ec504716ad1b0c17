#include "realbrush/app/autosave.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <QCoreApplication>
#include <QDir>
#include <QFileInfo>
#include <QLockFile>
#include <QStandardPaths>

#include <nlohmann/json.hpp>

#include "realbrush/app/paint_session.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace realbrush::app {

namespace {
const char* const kScript = "session.json";
const char* const kLock = "lock";
}  // namespace

QString Autosave::defaultRoot() {
  return QStandardPaths::writableLocation(QStandardPaths::AppDataLocation) + QStringLiteral("/autosave");
}

Autosave::Autosave(const QString& root) : root_(root) {
  const QString name = QStringLiteral("%1-%2").arg(QCoreApplication::applicationPid()).arg(QDateTime::currentMSecsSinceEpoch());
  dir_ = QDir(root).filePath(name);
  if (!QDir().mkpath(dir_)) throw std::runtime_error(dir_.toStdString() + ": cannot create the autosave folder");
  lock_ = new QLockFile(QDir(dir_).filePath(kLock));
  lock_->setStaleLockTime(0);  // stale only when its process is gone, however long it ran
  if (!lock_->tryLock(0)) {
    delete lock_;
    lock_ = nullptr;
    throw std::runtime_error(dir_.toStdString() + ": cannot lock the autosave folder");
  }
}

Autosave::~Autosave() {
  if (lock_) lock_->unlock();
  delete lock_;
  QDir(dir_).removeRecursively();
}

void Autosave::write(const PaintSession& session) {
  const fs::path dir(dir_.toStdString());
  const std::string png = "canvas-" + std::to_string(writes_ + 1) + ".png";
  // 1. the canvas under a new name (the committed script still names the old one);
  session.savePng(dir / png);
  // 2. the script naming it: its rename is the commit.
  json j = session.script();
  j["autosave"] = {{"canvas_png", png},
                   {"saved_at", QDateTime::currentDateTimeUtc().toString(Qt::ISODateWithMs).toStdString()},
                   {"painted_strokes", session.paintedStrokeCount()},
                   {"revision", session.revision()}};
  const std::string text = j.dump(1) + "\n";
  writeAtomically(dir / kScript, [&](const fs::path& p) {
    std::ofstream o(p, std::ios::binary);
    o << text;
    o.close();
    return static_cast<bool>(o);
  });
  ++writes_;
  // 3. older canvases (and temporaries a kill left) go.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n == png || n == kScript || n == kLock) continue;
    if (n.rfind("canvas-", 0) == 0 || n.find(".tmp-") != std::string::npos) fs::remove(e.path(), ec);
  }
}

std::vector<CrashedSession> Autosave::findCrashed(const QString& root) {
  std::vector<CrashedSession> out;
  const QDir r(root);
  for (const QString& name : r.entryList(QDir::Dirs | QDir::NoDotAndDotDot)) {
    const QString dir = r.filePath(name);
    {
      QLockFile lock(QDir(dir).filePath(kLock));
      lock.setStaleLockTime(0);
      if (!lock.tryLock(0)) continue;  // its window is running (this one or another)
    }  // unlocked: the folder is free to recover or remove
    CrashedSession c;
    c.dir = dir;
    c.script = QDir(dir).filePath(kScript);
    try {
      std::ifstream in(c.script.toStdString(), std::ios::binary);
      if (!in) throw std::runtime_error("no autosave");
      const json j = json::parse(in);
      const json& a = j.at("autosave");
      c.png = QDir(dir).filePath(QString::fromStdString(a.at("canvas_png").get<std::string>()));
      if (!QFileInfo::exists(c.png)) throw std::runtime_error("no canvas");
      c.strokes = a.at("painted_strokes").get<int>();
      c.saved_at = QDateTime::fromString(QString::fromStdString(a.at("saved_at").get<std::string>()), Qt::ISODateWithMs);
      if (j.contains("library") && j["library"].is_string()) c.library = QString::fromStdString(j["library"].get<std::string>());
    } catch (const std::exception&) {
      // A window that died before its first autosave (or an unreadable one): nothing to offer.
      discard(dir);
      continue;
    }
    out.push_back(std::move(c));
  }
  std::sort(out.begin(), out.end(), [](const CrashedSession& a, const CrashedSession& b) { return a.saved_at > b.saved_at; });
  return out;
}

void Autosave::discard(const QString& dir) { QDir(dir).removeRecursively(); }

}  // namespace realbrush::app
