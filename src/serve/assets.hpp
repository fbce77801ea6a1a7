// The page's files (src/serve/page/), compiled into the binary by embed.py: the live view needs
// nothing from the internet or the file system to draw itself.
#pragma once

#include <string_view>

namespace tvvr::serve {

struct asset {
    std::string_view path;          // "/", "/app.js", "/style.css"
    std::string_view content_type;  // with charset
    std::string_view body;
};

// The asset served at `path`, or nullptr.
const asset* find_asset(std::string_view path);

}  // namespace tvvr::serve
