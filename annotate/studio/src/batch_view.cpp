#include "realbrush/studio/batch_view.hpp"

#include <algorithm>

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
enum { kExtracted = 0, kSuspect = 1, kFailed = 2, kWaiting = 3, kNotDone = 4 };
/// One exemplar of a batch, listed before any is extracted.
struct Job {
  std::int64_t id;
  std::string medium, name;
};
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
  cancel_ = new QPushButton(tr("Cancel"));
  cancel_->setObjectName(QStringLiteral("cancelBatch"));
  cancel_->setToolTip(tr("Stop after the exemplar being extracted; the rest are left as they are"));
  cancel_->setEnabled(false);
  connect(cancel_, &QPushButton::clicked, this, &BatchView::cancel);
  row->addWidget(cancel_);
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

BatchView::~BatchView() {
  if (stop_) *stop_ = true;  // a closing window waits for one exemplar, not the whole batch
  pool_.waitForDone();
}

void BatchView::cancel() {
  if (!busy_ || !stop_ || *stop_) return;
  *stop_ = true;
  cancel_->setEnabled(false);
  status_->setText(tr("Cancelling: the exemplar being extracted is finished and stored, the rest are left as they are..."));
}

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

void BatchView::setOutcome(std::int64_t id, int state, const QString& reason) {
  QTreeWidgetItem* it = nullptr;
  for (int i = 0; i < results_->topLevelItemCount() && !it; ++i)
    if (results_->topLevelItem(i)->data(0, Qt::UserRole).toLongLong() == id) it = results_->topLevelItem(i);
  if (!it) return;
  const QString result = state == kFailed    ? tr("failed")
                         : state == kSuspect ? tr("suspect")
                         : state == kWaiting ? tr("waiting")
                         : state == kNotDone ? tr("not extracted")
                                             : tr("extracted");
  it->setText(2, result);
  it->setText(3, reason);
  it->setData(2, Qt::UserRole, state);
  it->setToolTip(3, reason);
  const QColor c = state == kFailed                         ? QColor(180, 0, 0)
                   : state == kSuspect                      ? QColor(190, 110, 0)
                   : state == kWaiting || state == kNotDone ? QColor(120, 120, 120)
                                                            : palette().color(QPalette::Text);
  for (int k = 0; k < 4; ++k) it->setForeground(k, c);
  if (state == kFailed) ++failed_;
  else if (state == kSuspect) ++suspect_;
  else if (state == kExtracted) ++extracted_;
  else if (state == kNotDone) ++not_done_;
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
  extracted_ = suspect_ = failed_ = not_done_ = 0;
  results_->clear();
  run_->setEnabled(false);
  medium_->setEnabled(false);
  cancel_->setEnabled(true);
  progress_->setRange(0, 0);
  status_->setText(tr("Extracting..."));
  const std::string file = file_.toStdString();
  const QString medium = medium_->currentData().toString();
  stop_ = std::make_shared<std::atomic<bool>>(false);
  auto stop = stop_;
  QtConcurrent::run(&pool_, [this, file, medium, stop] {
    QString error;
    try {
      db::Library lib = db::Library::open(file);
      // The batch is listed first (the list shows what is still to do), then each exemplar
      // goes through extractLibrary on its own: its records are stored in one transaction
      // (replaceDerived / markFailed) before the next starts, so a cancel between two leaves
      // every exemplar either extracted again or as it was.
      std::vector<db::Medium> media;
      if (!medium.isEmpty()) {
        auto m = lib.findMedium(medium.toStdString());
        if (!m) throw db::Error(file + ": no medium named '" + medium.toStdString() + "'");
        media.push_back(*m);
      } else {
        media = lib.media();
      }
      std::vector<Job> jobs;
      for (const auto& m : media)
        for (const auto& e : lib.exemplars(m.id)) jobs.push_back({e.id, m.name, e.name});
      const int total = static_cast<int>(jobs.size());
      QMetaObject::invokeMethod(this, [this, jobs, total] {
        progress_->setRange(0, std::max(total, 1));
        progress_->setValue(0);
        for (const auto& j : jobs) {
          auto* it = new QTreeWidgetItem(results_, {q(j.name), q(j.medium), QString(), QString()});
          it->setData(0, Qt::UserRole, QVariant::fromValue<qlonglong>(j.id));
          setOutcome(j.id, kWaiting, QString());
        }
      }, Qt::QueuedConnection);
      int done = 0;
      for (const auto& j : jobs) {
        if (*stop) break;
        annotate::ExemplarFilter f;
        f.medium = j.medium;
        f.exemplar = j.name;
        int state = kFailed;
        QString reason;
        try {
          annotate::extractLibrary(lib, f, [&](int, int, const annotate::ExemplarOutcome& o) {
            state = !o.extracted ? kFailed : !o.suspect.empty() ? kSuspect : kExtracted;
            reason = q(!o.extracted ? o.reason : o.suspect);
          });
        } catch (const annotate::ExtractError& e) {  // deleted or renamed since it was listed
          state = kNotDone;
          reason = q(e.what());
        }
        ++done;
        const std::int64_t id = j.id;
        QMetaObject::invokeMethod(this, [=, this] {
          progress_->setValue(done);
          setOutcome(id, state, reason);
          emit exemplarFinished(done, total);
        }, Qt::QueuedConnection);
      }
    } catch (const std::exception& e) {
      error = q(e.what());
    }
    return error;
  }).then(this, [this, stop](const QString& error) {
    busy_ = false;
    run_->setEnabled(true);
    medium_->setEnabled(true);
    cancel_->setEnabled(false);
    if (progress_->maximum() == 0) progress_->setRange(0, 1);
    // What a cancel (or an error) left: listed as not extracted, unchanged in the library.
    for (int i = 0; i < results_->topLevelItemCount(); ++i) {
      QTreeWidgetItem* it = results_->topLevelItem(i);
      if (it->data(2, Qt::UserRole).toInt() == kWaiting)
        setOutcome(it->data(0, Qt::UserRole).toLongLong(), kNotDone,
                   *stop ? tr("cancelled before it: left as it was") : tr("not reached: left as it was"));
    }
    // Failed first, then suspect, then extracted, then the ones not done; each in the order extracted.
    QList<QTreeWidgetItem*> items;
    while (results_->topLevelItemCount() > 0) items << results_->takeTopLevelItem(0);
    for (int want : {kFailed, kSuspect, kExtracted, kNotDone})
      for (QTreeWidgetItem* it : items)
        if (it->data(2, Qt::UserRole).toInt() == want) results_->addTopLevelItem(it);
    applyFilter();
    const QString counts = tr("%1 extracted, %2 suspect, %3 failed").arg(extracted_).arg(suspect_).arg(failed_);
    if (!error.isEmpty())
      status_->setText(tr("Stopped: %1 (%2 before; %3 not extracted)").arg(error, counts).arg(not_done_));
    else if (*stop && not_done_ > 0)
      status_->setText(tr("Cancelled: %1; %2 not extracted, left as they were.").arg(counts).arg(not_done_));
    else
      status_->setText(counts + QStringLiteral("."));
    stop_.reset();
    emit finished(extracted_, suspect_, failed_);
  });
}

}  // namespace realbrush::studio
