// SPDX-License-Identifier: BSD-3-Clause
// Writes the protocol's samples as TypeScript for the web_protocol test:
//   write_protocol_samples OUT_DIR WEB_DIR
// OUT_DIR/samples.ts declares each sample as a constant of its protocol.ts type, and
// OUT_DIR/tsconfig.json extends the page's settings, so `tsc -p OUT_DIR` checks them: an
// undeclared key is an excess property, a missing required key a missing property.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include "protocol_samples.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: write_protocol_samples OUT_DIR WEB_DIR\n";
    return 2;
  }
  const std::filesystem::path out = argv[1];
  const std::filesystem::path web = std::filesystem::absolute(argv[2]);
  std::filesystem::create_directories(out);
  const auto samples = ignav::viewer::testing::protocol_samples();
  std::set<std::string> types;
  for (const auto& s : samples) types.insert(s.type);
  std::ofstream ts(out / "samples.ts");
  ts << "// Written by write_protocol_samples: the server's messages, checked against the page's types.\nimport type { ";
  for (auto it = types.begin(); it != types.end(); ++it) ts << (it == types.begin() ? "" : ", ") << *it;
  const auto relative = std::filesystem::relative(web / "src" / "protocol", std::filesystem::absolute(out));
  ts << " } from '" << relative.generic_string() << "';\n\n";
  for (const auto& s : samples) ts << "export const " << s.name << ": " << s.type << " = " << s.message.dump(2) << ";\n\n";
  std::ofstream config(out / "tsconfig.json");
  config << nlohmann::json{{"extends", (web / "tsconfig.json").string()}, {"include", {"samples.ts"}}}.dump(2) << "\n";
  return ts && config ? 0 : 1;
}
