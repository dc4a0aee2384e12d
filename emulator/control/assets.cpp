// Lookup of the embedded dashboard assets (see assets.hpp) and their Content-Type.
#include "emulator/control/assets.hpp"

namespace lss::control {
namespace {

struct TypeRow {
  std::string_view extension;
  std::string_view content_type;
};

/// File extension -> Content-Type of what the page may hold.
constexpr TypeRow kTypes[] = {
    {".html", "text/html; charset=utf-8"},
    {".js", "text/javascript; charset=utf-8"},
    {".mjs", "text/javascript; charset=utf-8"},
    {".css", "text/css; charset=utf-8"},
    {".json", "application/json"},
    {".map", "application/json"},
    {".svg", "image/svg+xml"},
    {".png", "image/png"},
    {".ico", "image/x-icon"},
    {".txt", "text/plain; charset=utf-8"},
};

}  // namespace

std::string_view content_type_for(std::string_view path) {
  const auto slash = path.rfind('/');
  const std::string_view name = slash == std::string_view::npos ? path : path.substr(slash + 1);
  const auto dot = name.rfind('.');
  if (dot != std::string_view::npos)
    for (const TypeRow& row : kTypes)
      if (name.substr(dot) == row.extension) return row.content_type;
  return "application/octet-stream";
}

bool is_static_path(std::string_view path) { return path == "/" || path.substr(0, 4) == "/ui/"; }

std::optional<StaticFile> find_static(std::string_view path) {
  if (path == "/") path = "/ui/index.html";
  for (const WebAsset& a : web_assets())
    if (a.path == path) return StaticFile{content_type_for(a.path), a.body};
  return std::nullopt;
}

}  // namespace lss::control
