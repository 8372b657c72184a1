#pragma once
// Command-line options that take the names of an enum's table (pyre/enum_names.hpp):
// the option holds the enum, and a wrong name is exit 2 listing the names.
#include "pyre/core/enum_names.hpp"

#include <CLI/CLI.hpp>

#include <string>
#include <type_traits>

namespace pyre::cli {

template <typename Enum, std::size_t N>
CLI::Validator enum_names(const EnumName<Enum> (&table)[N]) {
    const EnumName<Enum>* entries = table;
    const std::string names = names_list(table);
    std::string desc;
    for (std::size_t k = 0; k < N; ++k) desc += (k ? "|" : "") + std::string(table[k].name);
    return CLI::Validator(
        [entries, names](std::string& input) -> std::string {
            for (std::size_t k = 0; k < N; ++k)
                if (input == entries[k].name) {
                    // CLI11 then reads the enum through its underlying integer.
                    input = std::to_string(static_cast<std::underlying_type_t<Enum>>(entries[k].value));
                    return {};
                }
            return "'" + input + "': expected " + names;
        },
        desc, "enum names");
}

}  // namespace pyre::cli
