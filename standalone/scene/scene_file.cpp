#include "scene/scene_file.hpp"

#include "pyre/core/error.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace pyre::embedded {
extern const char default_scene_toml[];
}

namespace pyre::sim {
namespace {

const char* velocity_advection_name(VelocityAdvection a) {
    return a == VelocityAdvection::MacCormack ? "maccormack" : "semi-lagrangian";
}

constexpr double kInf = std::numeric_limits<double>::infinity();

// An allowed interval for a number; `what` says its unit or meaning in messages.
struct Range {
    double lo;
    double hi;
    bool lo_open;
    bool hi_open;
    const char* what;

    bool contains(double v) const {
        return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    }
    std::string text() const {
        const auto bound = [](double b) { return std::isinf(b) ? std::string("inf") : fmt::format("{}", b); };
        return fmt::format("{}{}, {}{} {}", lo_open ? "(" : "[", bound(lo), bound(hi), hi_open ? ")" : "]",
                           what);
    }
};

Range closed(double lo, double hi, const char* what) { return {lo, hi, false, false, what}; }
Range positive(double hi, const char* what) { return {0.0, hi, true, false, what}; }

std::string where(const std::string& source, const toml::source_region& region) {
    if (region.begin.line == 0) return source;
    return fmt::format("{}:{}:{}", source, region.begin.line, region.begin.column);
}

[[noreturn]] void fail(const std::string& source, const toml::node& node, const std::string& key,
                       const std::string& reason) {
    throw Error(ErrorKind::InvalidArgument,
                fmt::format("{}: scene key '{}' {}", where(source, node.source()), key, reason));
}

const char* type_name(const toml::node& node) {
    switch (node.type()) {
        case toml::node_type::table: return "a table";
        case toml::node_type::array: return "an array";
        case toml::node_type::string: return "a string";
        case toml::node_type::integer: return "an integer";
        case toml::node_type::floating_point: return "a number";
        case toml::node_type::boolean: return "a boolean";
        default: return "a date/time";
    }
}

// Reads the keys of one TOML table, remembering which were consumed so that the
// rest can be reported as unknown.
class TableReader {
public:
    TableReader(const toml::table& table, std::string prefix, const std::string& source)
        : table_(table), prefix_(std::move(prefix)), source_(source) {}

    std::string full(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
    const toml::node* find(const std::string& key) {
        known_.insert(key);
        return table_.get(key);
    }

    double number_value(const toml::node& n, const std::string& key, const Range& range) {
        double v = 0.0;
        if (auto i = n.as_integer()) v = static_cast<double>(i->get());
        else if (auto f = n.as_floating_point()) v = f->get();
        else fail(source_, n, key, fmt::format("must be a number, got {}", type_name(n)));
        if (!range.contains(v))
            fail(source_, n, key, fmt::format("= {} is out of range: allowed {}", v, range.text()));
        return v;
    }
    void number(const std::string& key, double& out, const Range& range) {
        if (auto* n = find(key)) out = number_value(*n, full(key), range);
    }
    void integer(const std::string& key, int& out, int lo, int hi, const char* what) {
        auto* n = find(key);
        if (!n) return;
        auto i = n->as_integer();
        if (!i) fail(source_, *n, full(key), fmt::format("must be an integer, got {}", type_name(*n)));
        if (i->get() < lo || i->get() > hi)
            fail(source_, *n, full(key),
                 fmt::format("= {} is out of range: allowed [{}, {}] {}", i->get(), lo, hi, what));
        out = static_cast<int>(i->get());
    }
    void boolean(const std::string& key, bool& out) {
        auto* n = find(key);
        if (!n) return;
        auto b = n->as_boolean();
        if (!b) fail(source_, *n, full(key), fmt::format("must be true or false, got {}", type_name(*n)));
        out = b->get();
    }
    void string(const std::string& key, std::string& out, std::size_t max_bytes) {
        auto* n = find(key);
        if (!n) return;
        auto s = n->as_string();
        if (!s) fail(source_, *n, full(key), fmt::format("must be a string, got {}", type_name(*n)));
        if (s->get().size() > max_bytes)
            fail(source_, *n, full(key), fmt::format("is {} bytes long: allowed at most {}", s->get().size(), max_bytes));
        out = s->get();
    }
    void vec3(const std::string& key, Vec3d& out, const Range& range) {
        auto* n = find(key);
        if (!n) return;
        auto a = n->as_array();
        if (!a || a->size() != 3)
            fail(source_, *n, full(key), fmt::format("must be an array of 3 numbers [x, y, z] ({})", range.what));
        for (int c = 0; c < 3; ++c)
            out[c] = number_value(*a->get(c), fmt::format("{}[{}]", full(key), c), range);
    }
    void cells(const std::string& key, std::array<int, 3>& out, int lo, int hi) {
        auto* n = find(key);
        if (!n) return;
        auto a = n->as_array();
        if (!a || a->size() != 3)
            fail(source_, *n, full(key), "must be an array of 3 integers [nx, ny, nz] (cells)");
        for (int c = 0; c < 3; ++c) {
            const auto* e = a->get(c);
            const std::string k = fmt::format("{}[{}]", full(key), c);
            auto i = e->as_integer();
            if (!i) fail(source_, *e, k, fmt::format("must be an integer, got {}", type_name(*e)));
            if (i->get() < lo || i->get() > hi)
                fail(source_, *e, k, fmt::format("= {} is out of range: allowed [{}, {}] cells", i->get(), lo, hi));
            out[c] = static_cast<int>(i->get());
        }
    }
    const toml::table* subtable(const std::string& key) {
        auto* n = find(key);
        if (!n) return nullptr;
        if (!n->is_table()) fail(source_, *n, full(key), fmt::format("must be a table, got {}", type_name(*n)));
        return n->as_table();
    }

    // Every key of the table not asked for is an error listing the allowed ones.
    void reject_unknown() const {
        for (auto&& [k, v] : table_) {
            const std::string name(k.str());
            if (known_.count(name)) continue;
            std::string allowed;
            for (const auto& a : known_) allowed += (allowed.empty() ? "" : ", ") + a;
            throw Error(ErrorKind::InvalidArgument,
                        fmt::format("{}: unknown scene key '{}' (allowed{}: {})", where(source_, k.source()),
                                    full(name), prefix_.empty() ? "" : " in [" + prefix_ + "]", allowed));
        }
    }
    const toml::node* node(const std::string& key) const { return table_.get(key); }
    const toml::table& table() const { return table_; }

private:
    const toml::table& table_;
    std::string prefix_;
    const std::string& source_;
    std::set<std::string> known_;
};

// A key that does not apply to a source's shape is an error, not silently ignored.
void reject_for_shape(const TableReader& r, const std::string& key, const char* shape, const std::string& source) {
    if (auto* n = r.node(key))
        fail(source, *n, r.full(key), fmt::format("does not apply to a {} source", shape));
}

// A [[source]] table, or with `still` an [[initial_fuel]] region (no injection speed).
FuelSource read_source(const toml::table& t, const std::string& prefix, const std::string& source, bool still) {
    TableReader r(t, prefix, source);
    FuelSource s;
    std::string shape = "sphere";
    r.string("shape", shape, 16);
    if (shape == "sphere") s.shape = SourceShape::Sphere;
    else if (shape == "box") s.shape = SourceShape::Box;
    else if (shape == "disc") s.shape = SourceShape::Disc;
    else fail(source, *r.node("shape"), r.full("shape"), fmt::format("= \"{}\": allowed \"sphere\", \"box\", \"disc\"", shape));
    r.vec3("centre_m", s.centre_m, closed(-1e4, 1e4, "metres"));
    if (still) {
        if (auto* n = r.node("speed_m_per_s"))
            fail(source, *n, r.full("speed_m_per_s"), "does not apply to initial fuel (it is still; use [[source]])");
        s.speed_m_per_s = 0.0;
    } else {
        r.number("speed_m_per_s", s.speed_m_per_s, closed(0.0, 100.0, "m/s"));
    }
    if (s.shape == SourceShape::Box) {
        reject_for_shape(r, "radius_m", "box", source);
        r.vec3("half_size_m", s.half_size_m, positive(1e4, "metres"));
    } else {
        reject_for_shape(r, "half_size_m", shape == "disc" ? "disc" : "sphere", source);
        r.number("radius_m", s.radius_m, positive(1e4, "metres"));
    }
    r.vec3("direction", s.direction, closed(-1e6, 1e6, "(any length, normalised)"));
    const double len = std::sqrt(s.direction[0] * s.direction[0] + s.direction[1] * s.direction[1] +
                                 s.direction[2] * s.direction[2]);
    if (len < 1e-6) fail(source, *r.node("direction"), r.full("direction"), "must not be the zero vector");
    // Normalised unless already unit length, so that written scenes read back bitwise.
    if (std::abs(len - 1.0) > 1e-9)
        for (auto& c : s.direction) c /= len;
    r.reject_unknown();
    return s;
}

// Checks between keys, after all were read.
void check_scene(const Scene& s, const toml::table& root, const std::string& source) {
    const auto node_of = [&](const char* section, const char* key) -> const toml::node& {
        if (auto* t = root.get(section); t && t->is_table())
            if (auto* n = t->as_table()->get(key)) return *n;
        return root;
    };
    if (!(s.T_ignition_K > s.T_air_K))
        fail(source, node_of("temperature", "T_ignition_K"), "temperature.T_ignition_K",
             fmt::format("= {} must exceed temperature.T_air_K = {}", s.T_ignition_K, s.T_air_K));
    if (!(s.T_max_K > s.T_ignition_K))
        fail(source, node_of("temperature", "T_max_K"), "temperature.T_max_K",
             fmt::format("= {} must exceed temperature.T_ignition_K = {}", s.T_max_K, s.T_ignition_K));
    if (s.rho_hot_kg_per_m3 > s.rho_fuel_kg_per_m3)
        fail(source, node_of("combustion", "rho_hot_kg_per_m3"), "combustion.rho_hot_kg_per_m3",
             fmt::format("= {} must not exceed combustion.rho_fuel_kg_per_m3 = {} (hot products expand)",
                         s.rho_hot_kg_per_m3, s.rho_fuel_kg_per_m3));
    if (s.adapt_white_K != 0.0 && (s.adapt_white_K < 1000.0 || s.adapt_white_K > 25000.0))
        fail(source, node_of("output", "adapt_white_K"), "output.adapt_white_K",
             fmt::format("= {} is out of range: allowed 0 (derived from T_max_K) or [1000, 25000] kelvin",
                         s.adapt_white_K));
    const double scalar_voxels = double(s.cells[0]) * s.cells[1] * s.cells[2] * std::pow(s.scalar_upres, 3);
    if (scalar_voxels > 2.0e9)
        fail(source, node_of("domain", "scalar_upres"), "domain.scalar_upres",
             fmt::format("gives {:.3g} scalar voxels (cells x upres^3): allowed at most 2e9", scalar_voxels));
    if (s.frame_count() < 1)
        fail(source, node_of("time", "duration_s"), "time.duration_s",
             fmt::format("= {} at {} fps gives no frame: allowed >= 1/fps", s.duration_s, s.fps));
    if (s.sources.empty())
        throw Error(ErrorKind::InvalidArgument,
                    fmt::format("{}: scene key 'source' is empty: the scene needs at least one [[source]] table",
                                source));
    const toml::array* sources = root.get("source") ? root.get("source")->as_array() : nullptr;
    for (size_t i = 0; i < s.sources.size(); ++i) {
        const auto& c = s.sources[i].centre_m;
        for (int a = 0; a < 3; ++a) {
            const double lo = s.origin_m[a], hi = s.origin_m[a] + s.cells[a] * s.cell_size_m;
            if (c[a] < lo || c[a] > hi) {
                const toml::node* n = sources ? sources->get(i) : nullptr;
                if (const auto* t = n ? n->as_table() : nullptr)
                    if (const auto* cn = t->get("centre_m")) n = cn;
                if (!n) n = &root;
                fail(source, *n, fmt::format("source[{}].centre_m{}", i, sources ? "" : " (of the default scene)"),
                     fmt::format("= [{}, {}, {}] lies outside the domain [{}, {}] x [{}, {}] x [{}, {}] metres",
                                 c[0], c[1], c[2], s.origin_m[0], s.origin_m[0] + s.cells[0] * s.cell_size_m,
                                 s.origin_m[1], s.origin_m[1] + s.cells[1] * s.cell_size_m, s.origin_m[2],
                                 s.origin_m[2] + s.cells[2] * s.cell_size_m));
            }
        }
    }
}

Scene read_scene(const toml::table& root, const std::string& source, const Scene& base) {
    Scene s = base;
    TableReader top(root, "", source);
    top.string("name", s.name, 1024);  // it travels in every frame's metadata
    if (auto* t = top.subtable("domain")) {
        TableReader r(*t, "domain", source);
        r.vec3("origin_m", s.origin_m, closed(-1e4, 1e4, "metres"));
        r.cells("cells", s.cells, 4, 2048);
        r.number("cell_size_m", s.cell_size_m, positive(100.0, "metres"));
        r.integer("scalar_upres", s.scalar_upres, 1, 8, "(scalar cells per velocity cell along an axis)");
        r.boolean("open_sides", s.open_sides);
        r.reject_unknown();
    }
    // Given [[source]] / [[initial_fuel]] tables replace the default scene's.
    const auto read_regions = [&](const char* key, bool still, std::vector<FuelSource>& out) {
        auto* n = top.find(key);
        if (!n) return;
        auto* a = n->as_array();
        if (!a) fail(source, *n, key, fmt::format("must be an array of tables: write [[{}]]", key));
        out.clear();
        for (size_t i = 0; i < a->size(); ++i) {
            auto* t = a->get(i)->as_table();
            if (!t) fail(source, *a->get(i), fmt::format("{}[{}]", key, i), fmt::format("must be a table: write [[{}]]", key));
            out.push_back(read_source(*t, fmt::format("{}[{}]", key, i), source, still));
        }
    };
    read_regions("source", false, s.sources);
    read_regions("initial_fuel", true, s.initial_fuel);
    if (auto* t = top.subtable("combustion")) {
        TableReader r(*t, "combustion", source);
        r.number("flame_speed_m_per_s", s.flame_speed_m_per_s, closed(0.0, 10.0, "m/s"));
        r.number("rho_fuel_kg_per_m3", s.rho_fuel_kg_per_m3, positive(1e3, "kg/m^3"));
        r.number("rho_hot_kg_per_m3", s.rho_hot_kg_per_m3, positive(1e3, "kg/m^3"));
        r.number("soot_yield_per_s", s.soot_yield_per_s, closed(0.0, 1e3, "1/s"));
        r.number("soot_decay_per_s", s.soot_decay_per_s, closed(0.0, 1e3, "1/s"));
        r.number("soot_inception_time_s", s.soot_inception_time_s, closed(0.0, 10.0, "seconds"));
        r.number("eddy_diffusivity_m2_per_s", s.eddy_diffusivity_m2_per_s, closed(0.0, 10.0, "m^2/s"));
        r.boolean("low_oxygen_smoke", s.low_oxygen_smoke);
        r.reject_unknown();
    }
    if (auto* t = top.subtable("temperature")) {
        TableReader r(*t, "temperature", source);
        r.number("T_air_K", s.T_air_K, closed(1.0, 1e4, "kelvin"));
        r.number("T_ignition_K", s.T_ignition_K, closed(1.0, 1e4, "kelvin"));
        r.number("T_max_K", s.T_max_K, closed(1.0, 1e4, "kelvin"));
        r.number("rise_time_s", s.temperature_curve.rise_time_s, positive(10.0, "seconds"));
        r.number("cooling_c_T_K_per_s", s.cooling_c_T_per_s, closed(0.0, 1e6, "K/s"));
        r.reject_unknown();
    }
    if (auto* t = top.subtable("forces")) {
        TableReader r(*t, "forces", source);
        r.number("buoyancy_alpha_m_per_s2_per_K", s.buoyancy_alpha_m_per_s2_K, closed(-10.0, 10.0, "m/s^2 per K"));
        r.number("vorticity_eps_fuel", s.vorticity_eps_fuel, closed(0.0, 100.0, "(dimensionless)"));
        r.number("vorticity_eps_hot", s.vorticity_eps_hot, closed(0.0, 100.0, "(dimensionless)"));
        r.reject_unknown();
    }
    if (auto* t = top.subtable("medium")) {
        TableReader r(*t, "medium", source);
        r.number("sigma_a_soot_per_m", s.sigma_a_soot_per_m, closed(0.0, 1e5, "1/m per unit soot density"));
        r.number("sigma_a_hot_gas_per_m", s.sigma_a_hot_gas_per_m, closed(0.0, 1e5, "1/m at T_max"));
        r.reject_unknown();
    }
    if (auto* t = top.subtable("time")) {
        TableReader r(*t, "time", source);
        r.number("duration_s", s.duration_s, positive(3600.0, "seconds"));
        r.number("fps", s.fps, positive(1000.0, "frames per second"));
        r.number("cfl", s.cfl, positive(10.0, "(cells per sub-step)"));
        r.number("pressure_tolerance", s.pressure_tolerance, {0.0, 0.1, true, false, "(relative residual)"});
        std::string advection = velocity_advection_name(s.velocity_advection);
        r.string("velocity_advection", advection, 32);
        if (advection == "semi-lagrangian") s.velocity_advection = VelocityAdvection::SemiLagrangian;
        else if (advection == "maccormack") s.velocity_advection = VelocityAdvection::MacCormack;
        else fail(source, *r.node("velocity_advection"), r.full("velocity_advection"),
                  fmt::format("= \"{}\": allowed \"semi-lagrangian\", \"maccormack\"", advection));
        r.reject_unknown();
    }
    if (auto* t = top.subtable("output")) {
        TableReader r(*t, "output", source);
        r.integer("emission_bands", s.emission_bands, 0, 64, "(spectral band grids per frame)");
        r.number("adapt_white_K", s.adapt_white_K, closed(0.0, 25000.0, "kelvin (0: derived from T_max_K)"));
        r.integer("checkpoint_every_frames", s.checkpoint_every_frames, 0, 100000, "frames (0: not by frames)");
        r.number("checkpoint_every_s", s.checkpoint_every_s, closed(0.0, 1e7, "seconds of wall time (0: not by time)"));
        r.reject_unknown();
    }
    top.reject_unknown();
    check_scene(s, root, source);
    return s;
}

}  // namespace

namespace {

// toml++ nests a table per segment of a dotted key (`a.b.c = 1`, `[a.b.c]`) by
// recursion, with no limit of its own (arrays and inline tables stop at 256 levels):
// some ten thousand segments on one line overflow the stack. A key cannot span lines,
// so a line with more separators than this, outside strings and comments, is refused
// before parsing. Scenes use two; the bound also counts the decimal points of numbers.
constexpr int kMaxDotsPerLine = 1000;

void require_shallow_keys(std::string_view text, const std::string& source_name) {
    int line = 1, dots = 0;
    char quote = 0;        // inside a '...' or "..." string (one-line strings only)
    bool comment = false;  // after an unquoted '#'
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
            dots = 0;
            quote = 0;
            comment = false;
            continue;
        }
        if (comment) continue;
        if (quote) {
            if (c == '\\' && quote == '"') ++i;  // an escape: the next character is literal
            else if (c == quote) quote = 0;
            continue;
        }
        if (c == '#') comment = true;
        else if (c == '"' || c == '\'') quote = c;
        else if (c == '.' && ++dots > kMaxDotsPerLine)
            throw Error(ErrorKind::InputFile,
                        fmt::format("{}:{}: not a valid scene file: more than {} dots on one line outside strings "
                                    "(keys nested deeper than any scene)", source_name, line, kMaxDotsPerLine));
    }
}

Scene parse_over(std::string_view toml_text, const std::string& source_name, const Scene& base) {
    require_shallow_keys(toml_text, source_name);
    toml::table root;
    try {
        root = toml::parse(toml_text, source_name);
    } catch (const toml::parse_error& e) {
        throw Error(ErrorKind::InputFile,
                    fmt::format("{}: not a valid scene file (TOML): {}", where(source_name, e.source()), e.description()));
    }
    return read_scene(root, source_name, base);
}

}  // namespace

Scene parse_scene(std::string_view toml_text, const std::string& source_name) {
    return parse_over(toml_text, source_name, default_scene());
}

Scene load_scene_file(const std::string& path) {
    // A directory, FIFO or device would read as empty (the default scene) or block.
    std::error_code ec;
    if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
        throw Error(ErrorKind::InputFile,
                    fmt::format("{}: not a regular file (a directory, FIFO or device): a scene is a TOML file", path));
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorKind::InputFile, fmt::format("{}: cannot open scene file (no such file or unreadable)", path));
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) throw Error(ErrorKind::InputFile, fmt::format("{}: cannot read scene file", path));
    return parse_scene(text.str(), path);
}

std::string_view default_scene_text() { return pyre::embedded::default_scene_toml; }

Scene default_scene() {
    static const Scene scene = parse_over(default_scene_text(), kEmbeddedSceneName, Scene{});
    return scene;
}

std::string scene_to_toml(const Scene& s) {
    // Every number as a TOML float in its shortest round-trip form: "-0" would read back
    // as the integer 0 and lose the sign.
    const auto num = [](double v) {
        std::string t = fmt::format("{}", v);
        if (t.find_first_of(".eEn") == std::string::npos) t += ".0";
        return t;
    };
    const auto v3 = [&](const Vec3d& v) { return fmt::format("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2])); };
    std::string out;
    // A TOML basic string: quote and backslash escaped, every control character but tab
    // as \uXXXX (TOML forbids them raw).
    std::string name;
    for (char c : s.name) {
        const auto u = static_cast<unsigned char>(c);
        if (c == '"' || c == '\\') name += std::string("\\") + c;
        else if ((u < 0x20 && c != '\t') || u == 0x7f) name += fmt::format("\\u{:04X}", static_cast<unsigned>(u));
        else name += c;
    }
    out += fmt::format("name = \"{}\"\n\n", name);
    out += fmt::format(
        "[domain]\norigin_m = {}\ncells = [{}, {}, {}]\ncell_size_m = {}\nscalar_upres = {}\nopen_sides = {}\n\n",
        v3(s.origin_m), s.cells[0], s.cells[1], s.cells[2], num(s.cell_size_m), s.scalar_upres, s.open_sides);
    const auto regions = [&](const char* key, const std::vector<FuelSource>& list, bool still) {
        for (const auto& src : list) {
            const char* shape = src.shape == SourceShape::Box ? "box" : src.shape == SourceShape::Disc ? "disc" : "sphere";
            out += fmt::format("[[{}]]\nshape = \"{}\"\ncentre_m = {}\n", key, shape, v3(src.centre_m));
            if (src.shape == SourceShape::Box) out += fmt::format("half_size_m = {}\n", v3(src.half_size_m));
            else out += fmt::format("radius_m = {}\n", num(src.radius_m));
            out += fmt::format("direction = {}\n", v3(src.direction));
            if (!still) out += fmt::format("speed_m_per_s = {}\n", num(src.speed_m_per_s));
            out += "\n";
        }
    };
    regions("source", s.sources, false);
    regions("initial_fuel", s.initial_fuel, true);
    out += fmt::format(
        "[combustion]\nflame_speed_m_per_s = {}\nrho_fuel_kg_per_m3 = {}\nrho_hot_kg_per_m3 = {}\n"
        "soot_yield_per_s = {}\nsoot_decay_per_s = {}\nsoot_inception_time_s = {}\neddy_diffusivity_m2_per_s = {}\n"
        "low_oxygen_smoke = {}\n\n",
        num(s.flame_speed_m_per_s), num(s.rho_fuel_kg_per_m3), num(s.rho_hot_kg_per_m3), num(s.soot_yield_per_s),
        num(s.soot_decay_per_s), num(s.soot_inception_time_s), num(s.eddy_diffusivity_m2_per_s), s.low_oxygen_smoke);
    out += fmt::format(
        "[temperature]\nT_air_K = {}\nT_ignition_K = {}\nT_max_K = {}\nrise_time_s = {}\ncooling_c_T_K_per_s = {}\n\n",
        num(s.T_air_K), num(s.T_ignition_K), num(s.T_max_K), num(s.temperature_curve.rise_time_s),
        num(s.cooling_c_T_per_s));
    out += fmt::format("[forces]\nbuoyancy_alpha_m_per_s2_per_K = {}\nvorticity_eps_fuel = {}\nvorticity_eps_hot = {}\n\n",
                       num(s.buoyancy_alpha_m_per_s2_K), num(s.vorticity_eps_fuel), num(s.vorticity_eps_hot));
    out += fmt::format("[medium]\nsigma_a_soot_per_m = {}\nsigma_a_hot_gas_per_m = {}\n\n", num(s.sigma_a_soot_per_m),
                       num(s.sigma_a_hot_gas_per_m));
    out += fmt::format("[time]\nduration_s = {}\nfps = {}\ncfl = {}\npressure_tolerance = {}\nvelocity_advection = \"{}\"\n\n",
                       num(s.duration_s), num(s.fps), num(s.cfl), num(s.pressure_tolerance),
                       velocity_advection_name(s.velocity_advection));
    out += fmt::format("[output]\nemission_bands = {}\nadapt_white_K = {}\ncheckpoint_every_frames = {}\n"
                       "checkpoint_every_s = {}\n",
                       s.emission_bands, num(s.adapt_white_K), s.checkpoint_every_frames, num(s.checkpoint_every_s));
    return out;
}

}  // namespace pyre::sim
