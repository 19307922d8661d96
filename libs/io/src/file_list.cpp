// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/file_list.hpp"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

#include <fmt/format.h>

namespace ignav::io {

namespace {

bool is_digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

/// <0, 0, >0 as a compares to b in natural order (0 also for img01 against img1).
int natural_compare(std::string_view a, std::string_view b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (is_digit(a[i]) && is_digit(b[j])) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && is_digit(a[ie])) ++ie;
      while (je < b.size() && is_digit(b[je])) ++je;
      std::size_t is = i, js = j;  // past the leading zeros
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      const std::size_t la = ie - is, lb = je - js;
      if (la != lb) return la < lb ? -1 : 1;
      if (const int c = a.substr(is, la).compare(b.substr(js, lb)); c != 0) return c;
      i = ie;
      j = je;
      continue;
    }
    if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]) ? -1 : 1;
    ++i;
    ++j;
  }
  if (i < a.size()) return 1;
  if (j < b.size()) return -1;
  return 0;
}

}  // namespace

bool natural_less(std::string_view a, std::string_view b) noexcept {
  const int c = natural_compare(a, b);
  return c != 0 ? c < 0 : a < b;
}

Result<std::vector<std::string>> list_files(const std::string& pattern, std::string_view what) {
  std::vector<std::string> files;
  std::error_code ec;
  if (std::filesystem::is_directory(pattern, ec)) {
    for (const auto& e : std::filesystem::directory_iterator(pattern, ec))
      if (e.is_regular_file(ec)) files.push_back(e.path().string());
  } else {
    glob_t g{};
    if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
    globfree(&g);
  }
  if (files.empty()) return fail(Errc::not_found, fmt::format("{} '{}' matches no file", what, pattern));
  std::sort(files.begin(), files.end(), [](const std::string& x, const std::string& y) { return natural_less(x, y); });
  return files;
}

}  // namespace ignav::io
