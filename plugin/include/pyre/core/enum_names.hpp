#pragma once
// One {value, name} table beside each enum that has names (wall methods, medium modes,
// quadratures, march orders, validation scenes). The names written into files and logs
// and the ones the command line accepts (standalone/enum_option.hpp) come from it.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace pyre {

template <typename Enum>
struct EnumName {
    Enum value;
    const char* name;
};

// The name of `value` in `table`; "?" for a value the table lacks.
template <typename Enum, std::size_t N>
constexpr const char* name_of(const EnumName<Enum> (&table)[N], Enum value) {
    for (const EnumName<Enum>& entry : table)
        if (entry.value == value) return entry.name;
    return "?";
}

// The value called `name` in `table`, or none.
template <typename Enum, std::size_t N>
std::optional<Enum> value_of(const EnumName<Enum> (&table)[N], std::string_view name) {
    for (const EnumName<Enum>& entry : table)
        if (name == entry.name) return entry.value;
    return std::nullopt;
}

// "a, b or c": the names for a message.
template <typename Enum, std::size_t N>
std::string names_list(const EnumName<Enum> (&table)[N]) {
    std::string out;
    for (std::size_t k = 0; k < N; ++k) {
        if (k > 0) out += k + 1 == N ? " or " : ", ";
        out += table[k].name;
    }
    return out;
}

}  // namespace pyre
