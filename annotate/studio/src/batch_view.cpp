#include "realbrush/studio/batch_view.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>

#include "realbrush/annotate/extract.hpp"
#include "realbrush/db/library.hpp"

namespace realbrush::studio {

namespace {
QString q(const std::string& s) { return QString::fromStdString(s); }
enum { kExtracted = 0, kSuspect = 1, kFailed = 2 };
}  // namespace

BatchView::BatchView(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("batchView"));
  pool_.setMaxThreadCount(1);
  auto* l = new QVBoxLayout(this);
  auto* row = new QHBoxLayout;
  row->addWidget(new QLabel(tr("Medium:")));
  medium_ = new QComboBox;
  medium_->setMinimumContentsLength(12);
  row->addWidget(medium_);
  run_ = new QPushButton(tr("Extract all"));
  run_->setObjectName(QStringLiteral("extractAll"));
  run_->setToolTip(tr("Extract every exemplar from its saved marks, as rb-annotate extract does"));
  connect(run_, &QPushButton::clicked, this, &BatchView::extractAll);
  row->addWidget(run_);
  problems_only_ = new QCheckBox(tr("Only failed and suspect"));
  connect(problems_only_, &QCheckBox::toggled, this, &BatchView::applyFilter);
  row->addWidget(problems_only_);
  row->addStretch(1);
  l->addLayout(row);
  progress_ = new QProgressBar;
  progress_->setRange(0, 1);
  progress_->setValue(0);
  progress_->setFormat(tr("%v / %m"));
  l->addWidget(progress_);
  status_ = new QLabel;
  status_->setWordWrap(true);
  l->addWidget(status_);
  results_ = new QTreeWidget;
  results_->setObjectName(QStringLiteral("batchResults"));
  results_->setRootIsDecorated(false);
  results_->setColumnCount(4);
  results_->setHeaderLabels({tr("Exemplar"), tr("Medium"), tr("Result"), tr("Why (double click: open in Annotate)")});
  for (int c = 0; c < 3; ++c) results_->header()->setSectionResizeMode(c, QHeaderView::ResizeToContents);
  connect(results_, &QTreeWidget::itemActivated, this,
          [this](QTreeWidgetItem* it) { emit openExemplar(it->data(0, Qt::UserRole).toLongLong()); });
  l->addWidget(results_, 1);
  setLibrary(QString());
}

BatchView::~BatchView() { pool_.waitForDone(); }

void BatchView::setLibrary(const QString& file) {
  file_ = file;
  const QString was = medium_->currentText();
  medium_->clear();
  medium_->addItem(tr("(all media)"), QString());
  if (!file.isEmpty()) {
    try {
      const db::Library lib = db::Library::open(file.toStdString(), db::OpenMode::ReadOnly);
      for (const auto& m : lib.media()) medium_->addItem(q(m.name), q(m.name));
    } catch (const std::exception& e) {
      status_->setText(q(e.what()));
    }
  }
  const int i = medium_->findText(was);
  if (i >= 0) medium_->setCurrentIndex(i);
  run_->setEnabled(!file.isEmpty() && !busy_);
}

bool BatchView::selectMedium(const QString& name) {
  const int i = name.isEmpty() ? 0 : medium_->findText(name);
  if (i < 0) return false;
  medium_->setCurrentIndex(i);
  return true;
}

QString BatchView::statusText() const { return status_->text(); }

void BatchView::addOutcome(std::int64_t id, const QString& medium, const QString& name, int state, const QString& reason) {
  const QString result = state == kFailed ? tr("failed") : state == kSuspect ? tr("suspect") : tr("extracted");
  auto* it = new QTreeWidgetItem(results_, {name, medium, result, reason});
  it->setData(0, Qt::UserRole, QVariant::fromValue<qlonglong>(id));
  it->setData(2, Qt::UserRole, state);
  it->setToolTip(3, reason);
  const QColor c = state == kFailed ? QColor(180, 0, 0) : state == kSuspect ? QColor(190, 110, 0) : QColor();
  if (c.isValid())
    for (int k = 0; k < 4; ++k) it->setForeground(k, c);
  (state == kFailed ? failed_ : state == kSuspect ? suspect_ : extracted_)++;
}

void BatchView::applyFilter() {
  for (int i = 0; i < results_->topLevelItemCount(); ++i) {
    QTreeWidgetItem* it = results_->topLevelItem(i);
    it->setHidden(problems_only_->isChecked() && it->text(2) == tr("extracted"));
  }
}

void BatchView::extractAll() {
  if (busy_ || file_.isEmpty()) return;
  busy_ = true;
  extracted_ = suspect_ = failed_ = 0;
  results_->clear();
  run_->setEnabled(false);
  medium_->setEnabled(false);
  progress_->setRange(0, 0);
  status_->setText(tr("Extracting..."));
  const std::string file = file_.toStdString();
  const QString medium = medium_->currentData().toString();
  QtConcurrent::run(&pool_, [this, file, medium] {
    QString error;
    try {
      db::Library lib = db::Library::open(file);
      annotate::ExemplarFilter f;
      if (!medium.isEmpty()) f.medium = medium.toStdString();
      annotate::extractLibrary(lib, f, [&](int done, int total, const annotate::ExemplarOutcome& o) {
        // Each exemplar is committed on its own (extractLibrary); the list follows it.
        const int state = !o.extracted ? kFailed : !o.suspect.empty() ? kSuspect : kExtracted;
        const QString reason = q(!o.extracted ? o.reason : o.suspect);
        const QString med = q(o.medium), name = q(o.name);
        const std::int64_t id = o.id;
        QMetaObject::invokeMethod(this, [=, this] {
          progress_->setRange(0, total);
          progress_->setValue(done);
          addOutcome(id, med, name, state, reason);
        }, Qt::QueuedConnection);
      });
    } catch (const std::exception& e) {
      error = q(e.what());
    }
    return error;
  }).then(this, [this](const QString& error) {
    busy_ = false;
    run_->setEnabled(true);
    medium_->setEnabled(true);
    if (progress_->maximum() == 0) progress_->setRange(0, 1);
    // Failed first, then suspect, then extracted; each in the order extracted.
    QList<QTreeWidgetItem*> items;
    while (results_->topLevelItemCount() > 0) items << results_->takeTopLevelItem(0);
    for (int want : {kFailed, kSuspect, kExtracted})
      for (QTreeWidgetItem* it : items)
        if (it->data(2, Qt::UserRole).toInt() == want) results_->addTopLevelItem(it);
    applyFilter();
    status_->setText(error.isEmpty() ? tr("%1 extracted, %2 suspect, %3 failed.").arg(extracted_).arg(suspect_).arg(failed_)
                                     : tr("Stopped: %1 (%2 extracted, %3 suspect, %4 failed before)")
                                           .arg(error).arg(extracted_).arg(suspect_).arg(failed_));
    emit finished(extracted_, suspect_, failed_);
  });
}

}  // namespace realbrush::studio
