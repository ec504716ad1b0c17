#include "realbrush/studio/library_view.hpp"

#include <QDir>
#include <QFileInfo>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSettings>
#include <QTreeWidget>
#include <QVBoxLayout>

#include "realbrush/db/library.hpp"

namespace realbrush::studio {

namespace {
constexpr int kMaxRecent = 10;
QString q(const std::string& s) { return QString::fromStdString(s); }
QString counts(const db::RoleCounts& c) {
  if (c.total() == 0) return QStringLiteral("-");
  QStringList parts;
  if (c.extracted) parts << QObject::tr("%1 extracted").arg(c.extracted);
  if (c.suspect) parts << QObject::tr("%1 suspect").arg(c.suspect);
  if (c.failed) parts << QObject::tr("%1 failed").arg(c.failed);
  if (c.annotated) parts << QObject::tr("%1 annotated").arg(c.annotated);
  return QObject::tr("%1 (%2)").arg(c.total()).arg(parts.join(QStringLiteral(", ")));
}
}  // namespace

LibraryView::LibraryView(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("libraryView"));
  auto* l = new QVBoxLayout(this);
  file_ = new QLabel;
  file_->setWordWrap(true);
  file_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  QFont f = file_->font();
  f.setPointSizeF(f.pointSizeF() * 1.2);
  file_->setFont(f);
  l->addWidget(file_);

  auto* row = new QHBoxLayout;
  auto* nw = new QPushButton(tr("New library..."));
  nw->setObjectName(QStringLiteral("newLibrary"));
  connect(nw, &QPushButton::clicked, this, &LibraryView::newRequested);
  auto* op = new QPushButton(tr("Open library..."));
  connect(op, &QPushButton::clicked, this, [this] { emit openRequested(QString()); });
  new_medium_ = new QPushButton(tr("New medium..."));
  new_medium_->setObjectName(QStringLiteral("newMedium"));
  new_medium_->setToolTip(tr("A medium is one physical paint or tool (oil, charcoal...): its photos and exemplars"));
  connect(new_medium_, &QPushButton::clicked, this, &LibraryView::newMediumRequested);
  row->addWidget(nw);
  row->addWidget(op);
  row->addWidget(new_medium_);
  row->addStretch(1);
  l->addLayout(row);

  auto* mg = new QGroupBox(tr("Media"));
  auto* ml = new QVBoxLayout(mg);
  media_ = new QTreeWidget;
  media_->setObjectName(QStringLiteral("mediaTree"));
  media_->setRootIsDecorated(false);
  media_->setColumnCount(6);
  media_->setHeaderLabels({tr("Medium"), tr("Photos"), tr("Shapes"), tr("Smears"), tr("Smudges"), tr("Description")});
  media_->header()->setSectionResizeMode(QHeaderView::ResizeToContents);
  media_->header()->setStretchLastSection(true);
  ml->addWidget(media_);
  l->addWidget(mg, 2);

  auto* rg = new QGroupBox(tr("Recent libraries (double click to open)"));
  auto* rl = new QVBoxLayout(rg);
  recent_ = new QListWidget;
  recent_->setObjectName(QStringLiteral("recentList"));
  connect(recent_, &QListWidget::itemActivated, this,
          [this](QListWidgetItem* it) { emit openRequested(it->data(Qt::UserRole).toString()); });
  rl->addWidget(recent_);
  l->addWidget(rg, 1);

  auto* hint = new QLabel(tr("Photos come in through Import (files and folders) or Capture (a tethered camera or "
                             "webcam); Annotate marks and extracts their exemplars. The command line does the same: "
                             "rb-capture, rb-annotate, rb-media."));
  hint->setWordWrap(true);
  l->addWidget(hint);
  setLibrary(QString());
  refreshRecent();
}

void LibraryView::setLibrary(const QString& file) {
  media_->clear();
  new_medium_->setEnabled(!file.isEmpty());
  if (file.isEmpty()) {
    file_->setText(tr("No library open. New library creates one (a .rblib file); Open library opens one."));
    return;
  }
  try {
    const db::Library lib = db::Library::open(file.toStdString(), db::OpenMode::ReadOnly);
    int photos = 0, exemplars = 0;
    for (const auto& m : lib.media()) {
      const db::MediumStats st = lib.stats(m.id);
      auto* it = new QTreeWidgetItem(media_, {q(m.name), QString::number(st.captures), counts(st.shape),
                                              counts(st.smear), counts(st.smudge), q(m.description)});
      it->setData(0, Qt::UserRole, QVariant::fromValue<qlonglong>(m.id));
      photos += st.captures;
      exemplars += st.shape.total() + st.smear.total() + st.smudge.total();
    }
    file_->setText(tr("%1\n%2 media, %3 photos, %4 exemplars")
                       .arg(QDir::toNativeSeparators(file))
                       .arg(media_->topLevelItemCount())
                       .arg(photos)
                       .arg(exemplars));
  } catch (const std::exception& e) {
    file_->setText(tr("%1: %2").arg(file, q(e.what())));
  }
}

QString LibraryView::summary() const { return file_->text(); }

QStringList LibraryView::recentLibraries() {
  QSettings s;
  QStringList out;
  for (const QString& f : s.value(QStringLiteral("recentLibraries")).toStringList())
    if (QFileInfo::exists(f) && !out.contains(f)) out << f;
  return out;
}

void LibraryView::addRecent(const QString& file) {
  const QString abs = QFileInfo(file).absoluteFilePath();
  QStringList l = recentLibraries();
  l.removeAll(abs);
  l.prepend(abs);
  while (l.size() > kMaxRecent) l.removeLast();
  QSettings().setValue(QStringLiteral("recentLibraries"), l);
}

void LibraryView::refreshRecent() {
  recent_->clear();
  for (const QString& f : recentLibraries()) {
    auto* it = new QListWidgetItem(tr("%1   (%2)").arg(QFileInfo(f).fileName(), QDir::toNativeSeparators(QFileInfo(f).absolutePath())));
    it->setData(Qt::UserRole, f);
    it->setToolTip(f);
    recent_->addItem(it);
  }
}

}  // namespace realbrush::studio
