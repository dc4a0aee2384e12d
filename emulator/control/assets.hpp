// The dashboard's static files, embedded into the binary at build time
// (web_assets.cmake): the page under emulator/control/web/ and the Debian
// JavaScript libraries it uses. They carry no data, so they need no token.
#pragma once

#include <optional>
#include <span>
#include <string_view>

namespace lss::control {

/// One embedded file and the URL path it is served at ("/ui/app.js").
struct WebAsset {
  std::string_view path;
  std::string_view body;
};

/// Every embedded asset (generated: web_assets_index.cpp).
std::span<const WebAsset> web_assets();

/// A file to serve: its Content-Type and bytes.
struct StaticFile {
  std::string_view content_type;
  std::string_view body;
};

/// The Content-Type of a file name by its extension (application/octet-stream when unknown).
std::string_view content_type_for(std::string_view path);

/// Whether `path` (no query) is in the static part of the URL space: "/" and "/ui/...".
bool is_static_path(std::string_view path);

/// The asset served at `path` ("/" is /ui/index.html), or nullopt.
std::optional<StaticFile> find_static(std::string_view path);

}  // namespace lss::control
