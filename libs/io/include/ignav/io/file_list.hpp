// SPDX-License-Identifier: BSD-3-Clause
// Lists of files named on the command line (`--images 'calib/*.png'`), in the order a person
// numbers them: natural order, so view2.png comes before view10.png.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "ignav/core/result.hpp"

namespace ignav::io {

/// a before b in natural order: runs of digits compare as numbers (leading zeros ignored, then the
/// shorter run first), everything else byte by byte; texts that compare equal so (img01, img1)
/// fall back to plain byte order, so the order is total.
[[nodiscard]] bool natural_less(std::string_view a, std::string_view b) noexcept;

/// The files a glob pattern matches, or a folder's regular files, in natural order. not_found
/// naming `what` and the pattern when there are none.
[[nodiscard]] Result<std::vector<std::string>> list_files(const std::string& pattern_or_folder, std::string_view what = "--images");

}  // namespace ignav::io
