#include "media_box.hpp"

#include <exception>

#include <QComboBox>
#include <QSignalBlocker>
#include <QVariant>

#include "realbrush/db/library.hpp"

namespace realbrush::studio::detail {

QString fillMedia(QComboBox* box, const QString& file) {
  const QString was = box->currentText();
  const QSignalBlocker b(box);
  box->clear();
  QString error;
  if (!file.isEmpty()) {
    try {
      const db::Library lib = db::Library::open(file.toStdString(), db::OpenMode::ReadOnly);
      for (const auto& m : lib.media())
        box->addItem(QString::fromStdString(m.name), QVariant::fromValue<qlonglong>(m.id));
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    }
  }
  const int i = box->findText(was);
  if (i >= 0) box->setCurrentIndex(i);
  return error;
}

std::optional<std::int64_t> chosenMedium(const QComboBox* box) {
  if (box->currentIndex() < 0) return std::nullopt;
  return box->currentData().toLongLong();
}

bool chooseMedium(QComboBox* box, const QString& name) {
  const int i = box->findText(name);
  if (i < 0) return false;
  box->setCurrentIndex(i);
  return true;
}

}  // namespace realbrush::studio::detail
