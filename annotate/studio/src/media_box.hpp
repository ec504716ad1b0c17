// Private to the studio: the media chooser the Import, Capture, Calibrate and Split views share.
#pragma once

#include <cstdint>
#include <optional>

#include <QString>

class QComboBox;

namespace realbrush::studio::detail {

/// Fills `box` with the media of the library `file` (none when `file` is empty), keeping the
/// medium chosen before by name, without emitting its change signals. Returns the error
/// when the library cannot be read, else an empty string.
QString fillMedia(QComboBox* box, const QString& file);
/// The id of the medium chosen in `box`, if any.
std::optional<std::int64_t> chosenMedium(const QComboBox* box);
/// Chooses the medium called `name`; false when `box` has none of that name.
bool chooseMedium(QComboBox* box, const QString& name);

}  // namespace realbrush::studio::detail
