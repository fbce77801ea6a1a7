// Loading the XML of .vti and .pvd files with the check pugixml leaves out.
#pragma once

#include <pugixml.hpp>

#include <set>
#include <string>
#include <string_view>

#include "common/error.hpp"

namespace tvvr {

// Parses `text` into `doc`; throws tvvr::error naming `name` when it is not well-formed, or when
// an element has an attribute twice (not well-formed XML, which pugixml accepts, keeping the
// first: `<DataArray Name="a" Name="b">` was read as array 'a').
inline void load_xml(pugi::xml_document& doc, std::string_view text, const std::string& name) {
    const auto r = doc.load_buffer(text.data(), text.size(), pugi::parse_default, pugi::encoding_utf8);
    if (!r) throw error(name + ": not well-formed XML (" + r.description() + " at byte " + std::to_string(r.offset) + ")");
    // Every element, without recursion (a deeply nested file must not exhaust the stack).
    for (pugi::xml_node n = doc.first_child(); n;) {
        if (n.type() == pugi::node_element) {
            std::set<std::string_view> seen;
            for (const auto a : n.attributes())
                if (!seen.insert(a.name()).second)
                    throw error(name + ": element <" + n.name() + "> has the attribute '" + a.name() +
                                "' twice (not well-formed XML)");
        }
        if (n.first_child()) {
            n = n.first_child();
            continue;
        }
        while (n && !n.next_sibling()) n = n.parent();
        if (n) n = n.next_sibling();
    }
}

}  // namespace tvvr
