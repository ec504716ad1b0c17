// rb-eval's outputs: Markdown reports, JSON figures and PNGs under one folder, each file
// written to a temporary name and renamed, so a failed run leaves the old report whole.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "realbrush/eval/coverage.hpp"
#include "realbrush/eval/realism.hpp"

namespace realbrush::eval {

/// Writes `bytes` to `file` through a temporary file in the same folder and a rename.
void writeFileAtomically(const std::filesystem::path& file, const std::string& bytes);
/// The same for a PNG (throws std::runtime_error naming the file when it cannot be encoded).
void writePngAtomically(const std::filesystem::path& file, const cv::Mat& image);

/// The accuracy table (Markdown): one row per medium and condition, with the 95% interval,
/// targets and trials; the paper's Table 1 single-stroke figures beside it.
std::string realismTable(const std::vector<RealismReport>& reports);
/// The study's console summary (plain text, one line per condition).
std::string realismSummary(const RealismReport& r);

/// Writes realism.md (contact sheets first), realism.json and contact-<medium>.png to `dir`.
/// `title` names what was measured (library file, commit).
void writeRealismReport(const std::vector<RealismReport>& reports, const std::filesystem::path& dir,
                        const std::string& title);

std::string coverageSummary(const CoverageReport& r);
/// Writes coverage-<medium>.md and coverage-<medium>.png; the capture sheet is written by the
/// tool (it draws with capture/), `sheet_png` names it for the report ("" = none).
void writeCoverageReport(const CoverageReport& r, const std::filesystem::path& dir, const std::string& title,
                         const std::string& sheet_png);

}  // namespace realbrush::eval
