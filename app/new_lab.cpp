// The new-lab skeleton (see new_lab.hpp).
#include "app/new_lab.hpp"

#include <filesystem>
#include <regex>
#include <stdexcept>

#include "app/templates.hpp"
#include "engine/recording.hpp"

namespace fs = std::filesystem;

namespace osclab::app {

namespace {

std::string fill(std::string text, const std::string& id, const std::string& title) {
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"@ID@", id}, {"@TITLE@", title}}) {
    for (std::size_t p = text.find(key); p != std::string::npos; p = text.find(key, p + value.size()))
      text.replace(p, key.size(), value);
  }
  return text;
}

}  // namespace

std::vector<std::string> writeLabSkeleton(const std::string& root, const std::string& name, const std::string& title) {
  if (!std::regex_match(name, std::regex("[A-Za-z0-9_-]+")))
    throw std::invalid_argument("NAME: expected letters, digits, '_' and '-' (like 09_impedance), got '" + name + "'");
  const fs::path base(root);
  const std::vector<std::pair<fs::path, const char*>> files = {
      {base / "labs" / (name + ".lua"), kTemplate_lab},
      {base / "docs" / "labs" / (name + ".md"), kTemplate_handout},
      {base / "starters" / (name + ".lua"), kTemplate_starter},
      {base / "solutions" / (name + ".lua"), kTemplate_solution},
  };
  for (const auto& [path, text] : files)
    if (fs::exists(path))
      throw std::runtime_error(path.lexically_normal().string() + " exists already; not overwriting it (choose another NAME or remove the file)");
  std::vector<std::string> written;
  for (const auto& [path, text] : files) {
    fs::create_directories(path.parent_path());
    writeFileAtomically(path.string(), fill(text, name, title));
    written.push_back(path.lexically_normal().string());
  }
  return written;
}

}  // namespace osclab::app
