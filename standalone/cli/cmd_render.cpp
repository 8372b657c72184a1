// `pyre render IN -o OUT.(exr|png) [options]`: the report's ray marcher over a VDB
// (rgb: baked `emission` (+ `emission_core`) + `density`; spectral: band grids or
// `temperature` (+ `emission_core` spread over the bands)), with the
// POV-Ray camera conventions, optional fire-lit walls, EXR (raw integral, float, with
// metadata) or PNG (through the OCIO display/view, with one metered exposure per
// sequence by default) output, and frame patterns.
#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli_support/display_exposure.hpp"
#include "cli_support/emission_space.hpp"
#include "cli/enum_option.hpp"
#include "cli/farm_options.hpp"
#include "cli_support/frames.hpp"
#include "cli_support/image_io.hpp"
#include "cli_support/progress.hpp"
#include "pyre/colour/colour_pipeline.hpp"
#include "pyre/core/error.hpp"
#include "pyre/medium/grid_medium.hpp"
#include "pyre/core/memory_limit.hpp"
#include "pyre/core/output_file.hpp"
#include "pyre/core/page_memory.hpp"
#include "pyre/render/render.hpp"
#include "pyre/colour/spectrum.hpp"
#include "pyre/core/version.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <utility>
#include <vector>

namespace fs = std::filesystem;

namespace pyre::cli {
namespace {

struct RenderOptions {
    std::string input, output, frames;
    int width = 512, height = 512;
    std::string eye, look_at, up = "0,1,0";
    double fov_deg = 40.0;
    double step_m = 0.0;  // 0: half a voxel
    double sigma_a_per_density = -1.0;
    Quadrature quadrature = Quadrature::Exact;
    MarchOrder order = MarchOrder::FrontToBack;
    MediumMode mode = MediumMode::Rgb;
    MediumLayout layout = MediumLayout::Auto;
    std::string wavelengths = "16";
    WallMethod walls = WallMethod::None;
    std::string wall_faces = "floor,sides";
    double wall_albedo = 0.5;
    double wall_opening = 0.25;
    bool wall_attenuate = false;
    std::string exposure = "auto";  // EV, or auto (display_exposure.hpp)
    // --exposure auto holds a sequence's float images until its exposure is known when
    // they fit in this many MiB (1 GiB: 1000 frames of 320x480, 70 of 1920x1080);
    // beyond it, the frames are metered in a pass of their own and loaded again.
    double exposure_memory_MiB = 1024.0;
    std::string display, view, colour_space, source_space;
    bool jitter = false;
    std::uint64_t seed = 0;
    double min_transmittance = 1e-4;
    double ambient_sigma_a = 0.0;
    bool no_skip = false;
    bool half = false;  // EXR of 16-bit halves
    std::string emission_grid = "emission", density_grid = "density",
                temperature_grid = "temperature", emission_core_grid = "emission_core";
    bool no_emission_core = false;
    bool density_grid_given = false, emission_core_grid_given = false;  // named on the command line
    FarmTaskOptions farm;
};

// The view a PNG gets when --view is not given: this one when the display has it (pyre's
// config does), else the display's default view.
constexpr const char* png_default_view = "Tone mapped";

// Max pixels per side and in all: beyond these an image is a typo, not a render.
constexpr int max_side_px = 32768;
constexpr double max_pixels = 2.5e8;

Vec3 parse_vec3(const std::string& text, const char* option) {
    std::stringstream ss(text);
    Vec3 v;
    char c1 = 0, c2 = 0;
    if (!(ss >> v.x >> c1 >> v.y >> c2 >> v.z) || c1 != ',' || c2 != ',' || !ss.eof() ||
        !std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        throw Error(ErrorKind::InvalidArgument,
                    fmt::format("{} '{}': expected three finite numbers X,Y,Z", option, text));
    return v;
}

// --wavelengths N | A-B | A-B:N  (A-B alone: 16 bands over [A, B] nm).
SpectralBands parse_wavelengths(const std::string& text) {
    SpectralBands bands;
    bands.count = 16;
    const auto bad = [&] {
        return Error(ErrorKind::InvalidArgument,
                     fmt::format("--wavelengths '{}': expected N, A-B or A-B:N (nm, 360 <= A < B "
                                 "<= 830, 1 <= N <= 400)", text));
    };
    try {
        const auto dash = text.find('-');
        if (dash == std::string::npos) {
            std::size_t used = 0;
            bands.count = std::stoi(text, &used);
            if (used != text.size()) throw bad();
        } else {
            const auto colon = text.find(':');
            std::size_t used = 0;
            bands.lambda_min_nm = std::stod(text.substr(0, dash), &used);
            if (used != dash) throw bad();
            const std::string hi = text.substr(dash + 1, colon == std::string::npos ? std::string::npos : colon - dash - 1);
            bands.lambda_max_nm = std::stod(hi, &used);
            if (used != hi.size()) throw bad();
            if (colon != std::string::npos) {
                bands.count = std::stoi(text.substr(colon + 1), &used);
                if (used != text.size() - colon - 1) throw bad();
            }
        }
    } catch (const std::invalid_argument&) {
        throw bad();
    } catch (const std::out_of_range&) {
        throw bad();
    }
    if (bands.count < 1 || bands.count > 400 || !(bands.lambda_min_nm >= 360.0) ||
        !(bands.lambda_max_nm <= 830.0) || !(bands.lambda_min_nm < bands.lambda_max_nm))
        throw bad();
    return bands;
}

std::array<bool, 6> parse_wall_faces(const std::string& text) {
    std::array<bool, 6> on{};
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item == "floor") on[static_cast<int>(BoxFace::YLow)] = true;
        else if (item == "ceiling") on[static_cast<int>(BoxFace::YHigh)] = true;
        else if (item == "sides") {
            for (BoxFace f : {BoxFace::XLow, BoxFace::XHigh, BoxFace::ZLow, BoxFace::ZHigh})
                on[static_cast<int>(f)] = true;
        } else if (item == "all") {
            on.fill(true);
        } else {
            throw Error(ErrorKind::InvalidArgument,
                        fmt::format("--wall-faces '{}': expected a comma list of floor, ceiling, "
                                    "sides, all", text));
        }
    }
    return on;
}

enum class OutputKind { Exr, Png };

OutputKind output_kind(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext == ".exr") return OutputKind::Exr;
    if (ext == ".png") return OutputKind::Png;
    throw Error(ErrorKind::InvalidArgument,
                fmt::format("-o '{}': the output must end in .exr or .png", path));
}

// Everything checked before any frame is rendered, so bad options leave no output.
struct Plan {
    RenderSettings settings;
    MediumOptions medium;
    std::unique_ptr<ColourPipeline> pipeline;
    // The whole --frames range (one camera, one metered exposure) and this task's share.
    FarmPlan farm;
    FramesToMake todo;  // the task's frames not yet done, each with its key
    OutputKind kind = OutputKind::Exr;  // every frame's (one pattern, one extension)
    std::optional<double> exposure_EV;  // --exposure EV; none: auto
    std::string display, view;          // PNG: resolved
};

std::optional<double> parse_exposure(const std::string& text) {
    if (text == "auto") return std::nullopt;
    std::size_t used = 0;
    double ev = 0.0;
    try {
        ev = std::stod(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != text.size() || !std::isfinite(ev) || std::abs(ev) > 64.0)
        throw Error(ErrorKind::InvalidArgument,
                    fmt::format("--exposure '{}': expected auto or a number of EV in [-64, 64]", text));
    return ev;
}

Plan make_plan(const RenderOptions& o, const GlobalOptions& g) {
    Plan p;
    p.farm = plan_farm_frames(o.input, o.output, o.frames, o.farm);
    p.exposure_EV = parse_exposure(o.exposure);
    for (const auto& f : p.farm.task) {
        p.kind = output_kind(f.output);
        // error_code forms: a name the file system refuses (too long, say) is the
        // writer's exit 4, naming it, not an exception here.
        std::error_code ec;
        if (fs::exists(f.input, ec) && fs::exists(f.output, ec) && fs::equivalent(f.input, f.output, ec))
            throw Error(ErrorKind::OutputFile, f.output + ": the output would overwrite the input");
        require_output_directory(f.output);
    }
    if (o.width < 1 || o.height < 1 || o.width > max_side_px || o.height > max_side_px ||
        double(o.width) * o.height > max_pixels)
        throw Error(ErrorKind::InvalidArgument,
                    fmt::format("--width/--height {}x{}: each side must lie in 1..{} and the image "
                                "hold at most {:.0f} pixels", o.width, o.height, max_side_px, max_pixels));
    if (!(o.step_m >= 0.0))  // 0 = automatic; CLI11 rejects an explicit 0 or negative step
        throw Error(ErrorKind::InvalidArgument, fmt::format("--step {}: the step must be > 0 metres", o.step_m));
    p.settings.march.quadrature = o.quadrature;
    p.settings.march.order = o.order;
    p.settings.march.step_m = o.step_m;
    p.settings.march.min_transmittance = o.min_transmittance;
    p.settings.march.ambient_sigma_a_per_m = o.ambient_sigma_a;
    p.settings.march.skip_empty = !o.no_skip;
    p.settings.jitter = o.jitter;
    p.settings.seed = o.seed;
    p.settings.walls.method = o.walls;
    p.settings.walls.enabled = parse_wall_faces(o.wall_faces);
    p.settings.walls.albedo.fill(static_cast<float>(o.wall_albedo));
    p.settings.walls.tree_opening = o.wall_opening;
    if (o.wall_attenuate && p.settings.walls.method != WallMethod::Exact)
        throw Error(ErrorKind::InvalidArgument, "--wall-attenuate needs --walls exact");
    p.settings.walls.attenuate = o.wall_attenuate;
    p.medium.mode = o.mode;
    p.medium.layout = o.layout;
    p.medium.memory_limit = memory_limit(g);
    // Checked in rgb mode too, where the bands are not used: a typo is an error either way.
    const SpectralBands bands = parse_wavelengths(o.wavelengths);
    if (p.medium.mode == MediumMode::Spectral) p.medium.bands = bands;
    if (o.sigma_a_per_density >= 0.0) p.medium.sigma_a_per_density_per_m = o.sigma_a_per_density;
    p.medium.emission_grid = o.emission_grid;
    p.medium.density_grid = o.density_grid;
    p.medium.temperature_grid = o.temperature_grid;
    p.medium.emission_core_grid = o.no_emission_core ? std::string() : o.emission_core_grid;
    // A grid named on the command line must be there (a typo would render without it).
    if (o.density_grid_given) p.medium.required_grids.push_back(o.density_grid);
    if (o.emission_core_grid_given && !o.no_emission_core) p.medium.required_grids.push_back(o.emission_core_grid);
    if (!o.eye.empty()) parse_vec3(o.eye, "--eye");
    if (!o.look_at.empty()) parse_vec3(o.look_at, "--look-at");
    parse_vec3(o.up, "--up");
    if (!(o.fov_deg > 0.0 && o.fov_deg < 180.0))
        throw Error(ErrorKind::InvalidArgument,
                    fmt::format("--fov {}: the horizontal field of view must lie in (0, 180) degrees", o.fov_deg));

    p.pipeline = std::make_unique<ColourPipeline>(ColourPipeline::load(g.ocio_config));
    if (p.kind != OutputKind::Png && (!o.display.empty() || !o.view.empty()))
        throw Error(ErrorKind::InvalidArgument,
                    fmt::format("{}: EXR output is the raw scene-linear integral, with no display or view; they "
                                "apply to PNG output", !o.display.empty() ? "--display" : "--view"));
    if (p.kind == OutputKind::Png) {
        const std::string display = o.display.empty() ? p.pipeline->default_display() : o.display;
        const auto displays = p.pipeline->displays();
        if (std::find(displays.begin(), displays.end(), display) == displays.end())
            throw Error(ErrorKind::InvalidArgument,
                        fmt::format("--display '{}': not a display of {}; it has: {}", display,
                                    p.pipeline->description(), fmt::join(displays, ", ")));
        const auto views = p.pipeline->views(display);
        if (!o.view.empty() && std::find(views.begin(), views.end(), o.view) == views.end())
            throw Error(ErrorKind::InvalidArgument,
                        fmt::format("--view '{}': not a view of display '{}' in {}; views: {}", o.view,
                                    display, p.pipeline->description(), fmt::join(views, ", ")));
        p.display = display;
        p.view = !o.view.empty() ? o.view
                 : std::find(views.begin(), views.end(), png_default_view) != views.end()
                     ? std::string(png_default_view)
                     : p.pipeline->default_view(display);
    }
    if (!o.colour_space.empty()) p.pipeline->require_emission_space(o.colour_space, "--colorspace");
    return p;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string vec_str(const Vec3& v) { return fmt::format("{:.9g},{:.9g},{:.9g}", v.x, v.y, v.z); }

// One camera for the whole sequence: given, or framing the first frame (its room when
// there are walls, else its medium).
Camera sequence_camera(const RenderOptions& o, const GridMedium& first, bool walls_on) {
    const Vec3 eye = o.eye.empty() ? Vec3() : parse_vec3(o.eye, "--eye");
    const Vec3 look = o.look_at.empty() ? Vec3() : parse_vec3(o.look_at, "--look-at");
    return camera_from_view(walls_on ? wall_room(first).box : first.bounds(), o.width, o.height, o.fov_deg,
                            o.eye.empty() ? nullptr : &eye, o.look_at.empty() ? nullptr : &look,
                            parse_vec3(o.up, "--up"));
}

// A frame's settings and output colour space: the emission's (file metadata), else the
// config's scene_linear; `convert` takes the rendered values there when the file's space
// belongs to another OCIO config (docs/colour.md, "Files from another config").
struct FrameColour {
    RenderSettings settings;
    std::string space;
    std::optional<Matrix3> convert;
};

FrameColour frame_colour(const Plan& plan, const RenderOptions& o, const GridMedium& medium, const std::string& input) {
    FrameColour f{plan.settings, {}, std::nullopt};
    if (medium.mode() == MediumMode::Spectral) {
        if (!o.source_space.empty())
            throw Error(ErrorKind::InvalidArgument,
                        "--source-space names the colour space of an rgb emission grid; --mode spectral makes its RGB "
                        "from the bands in --colorspace (default scene_linear)");
        // The bands are physical: the spectrum is made into this config's RGB, the
        // --colorspace given or scene_linear.
        f.space = o.colour_space.empty() ? plan.pipeline->scene_linear_space() : o.colour_space;
        // The baker's adaptation, so both modes land in the same colours.
        const double white_K = medium.adapting_white_K();
        const std::optional<XYZ> white = white_K > 0.0 ? std::optional<XYZ>(blackbody_xyz(white_K)) : std::nullopt;
        f.settings.spectral_to_rgb = spectral_to_rgb_matrix(medium.bands(), plan.pipeline->rgb_from_xyz(f.space, white));
        f.settings.spectral_colour_space = f.space;
    } else {
        EmissionSpace e = emission_space(
            *plan.pipeline, {medium.colour_space(), medium.colour_config(), medium.colour_space_roles()},
            o.source_space, input);
        f.space = std::move(e.space);
        f.convert = e.convert;
    }
    return f;
}

// The rendered image in the frame's output space (a matrix on the colour channels: the
// march is linear in the emission, the transmittance the same for every channel).
Image render_in_space(const GridMedium& medium, const Camera& camera, const FrameColour& f, RenderStats* stats = nullptr,
                      const std::function<void(long, long)>& progress = {}) {
    Image image = render(medium, camera, f.settings, stats, progress);
    if (f.convert && image.channels >= 3) {
        const Matrix3& m = *f.convert;
        const std::size_t pixels = image.pixels.size() / std::size_t(image.channels);
        for (std::size_t n = 0; n < pixels; ++n) {
            float* p = image.pixels.data() + n * std::size_t(image.channels);
            const auto rgb = m.apply({p[0], p[1], p[2]});
            for (int c = 0; c < 3; ++c) p[c] = static_cast<float>(rgb[std::size_t(c)]);
        }
    }
    image.colour_space = f.space;
    return image;
}

// Adds a preview render of `medium` (display_exposure.hpp's size, the same camera) to
// the meter.
void meter_frame(ExposureMeter& meter, const Plan& plan, const RenderOptions& o, const GridMedium& medium,
                 const std::string& input, const Camera& camera) {
    const FrameColour f = frame_colour(plan, o, medium, input);
    const auto [w, h] = exposure_preview_size(o.width, o.height);
    const Camera preview(camera.eye(), camera.look_at(), camera.up_hint(), camera.hfov_deg(), w, h);
    const std::array<double, 3> weights = plan.pipeline->luminance_weights(f.space);
    const Image image = render_in_space(medium, preview, f);
    ExposureMeter mine;
    mine.add(image, weights);
    // An emitter smaller than a preview pixel can fall between its rays: a frame whose
    // preview shows no light is metered at the output's size (where empty space costs
    // little to march), so a small bright fire is not shown at 0 EV, far too bright.
    if (!mine.exposure_EV() && (w < o.width || h < o.height)) {
        meter.add(render_in_space(medium, camera, f), weights);
        return;
    }
    meter.add(image, weights);
}

// One run of `pyre render` over its frames, in stages: load a frame's medium (the
// first one sets the camera for all), render it, and write it with its exposure. A PNG
// without --exposure EV gets one exposure for the whole run, metered on a preview
// render of every frame (display_exposure.hpp) before any PNG is written; every frame's
// image is held until then when they all fit in --exposure-memory, else each frame is
// loaded twice (a metering pass first).
class SequenceRender {
  public:
    SequenceRender(const RenderOptions& o, const GlobalOptions& g, Plan& plan, std::string survey_key)
        : o_(o), g_(g), plan_(plan), png_exposure_EV_(plan.exposure_EV), survey_key_(std::move(survey_key)) {
        const std::size_t image_bytes = std::size_t(o.width) * std::size_t(o.height) * 4 * sizeof(float);  // RGBA
        auto_exposure_ = plan.kind == OutputKind::Png && !plan.exposure_EV;
        hold_images_ = auto_exposure_ && !plan.todo.frames.empty() &&
                       double(plan.todo.frames.size() * image_bytes) <= o.exposure_memory_MiB * 1048576.0;
        // Counted with each frame's medium against the memory limit: this process as it
        // stands (libraries, colour pipeline, the caller's image reservation) and the
        // images held beyond the reservation's one.
        plan_.medium.held_bytes =
            resident_bytes_of_this_process() + (hold_images_ ? (plan.todo.frames.size() - 1) * image_bytes : 0);
    }

    // Renders and writes plan.todo (every frame of the range on one machine, the frames
    // left of a farm task's chunk); the camera and the exposure are the whole range's,
    // so a farm's frames are the bits of one machine's. A frame that fails to render
    // or write is reported and the others go on; a frame that cannot be metered stops
    // the run (no exposure without it). Returns the exit code.
    int run() {
        // The exposure a --survey file keeps for this range: no metering pass.
        if (auto_exposure_ && !o_.farm.survey.empty()) {
            if (const std::optional<SurveyValues> kept = read_survey(o_.farm.survey, survey_key_)) {
                const std::optional<double> ev = survey_number(*kept, "exposure_EV");
                const std::optional<double> mean_Y = survey_number(*kept, "weighted_mean_luminance");
                // Only what a meter can give (the bake's exposure range, a finite mean);
                // anything else is damage: metered again, and the file rewritten.
                if (ev && mean_Y && std::fabs(*ev) <= 64.0 && std::isfinite(*mean_Y) && *mean_Y >= 0.0) {
                    png_exposure_EV_ = *ev;
                    metered_mean_Y_ = *mean_Y;
                    metered_ = true;
                    if (!g_.quiet)
                        std::fprintf(stderr, "pyre render: exposure auto from %s: %.4f EV\n", o_.farm.survey.c_str(),
                                     *png_exposure_EV_);
                } else {
                    std::fprintf(stderr, "pyre render: warning: %s records no valid exposure: metered again\n",
                                 o_.farm.survey.c_str());
                }
            }
        }
        if (o_.farm.survey_only) {
            if (auto_exposure_ && !metered_) {
                for (const FramePaths& frame : plan_.farm.sequence) {
                    const GridMedium medium = load(frame);
                    meter_frame(meter_, plan_, o_, medium, frame.input, *camera_);
                }
                set_metered_exposure();
            } else if (!auto_exposure_ && !g_.quiet) {
                std::fprintf(stderr, "pyre render: --survey-only: nothing to survey (EXR, or --exposure given)\n");
            }
            return 0;
        }
        if (!auto_exposure_ || metered_) {
            if (plan_.todo.frames.front().frame != plan_.farm.sequence.front().frame)
                load(plan_.farm.sequence.front());  // the sequence's camera
            for (std::size_t i = 0; i < plan_.todo.frames.size(); ++i)
                attempt(plan_.todo.frames[i], [&] {
                    Rendered r = render_frame(i, /*add_to_meter=*/false);
                    write_frame(r);
                });
        } else if (hold_images_) {
            // Every frame of the range metered in order, the task's rendered at full
            // size on the same load.
            std::vector<Rendered> held;
            held.reserve(plan_.todo.frames.size());
            std::size_t next = 0;
            for (const FramePaths& frame : plan_.farm.sequence) {
                if (next < plan_.todo.frames.size() && plan_.todo.frames[next].frame == frame.frame) {
                    held.push_back(render_frame(next++, /*add_to_meter=*/true));
                } else {
                    const GridMedium medium = load(frame);
                    meter_frame(meter_, plan_, o_, medium, frame.input, *camera_);
                }
            }
            set_metered_exposure();
            for (Rendered& r : held) attempt(*r.frame, [&] { write_frame(r); });
        } else {
            const auto meter_start = std::chrono::steady_clock::now();
            for (const FramePaths& frame : plan_.farm.sequence) {
                const GridMedium medium = load(frame);  // sets the camera on the first frame
                meter_frame(meter_, plan_, o_, medium, frame.input, *camera_);
            }
            set_metered_exposure();
            if (!g_.quiet) std::fprintf(stderr, "pyre render: metering pass %.3f s\n", seconds_since(meter_start));
            for (std::size_t i = 0; i < plan_.todo.frames.size(); ++i)
                attempt(plan_.todo.frames[i], [&] {
                    Rendered r = render_frame(i, /*add_to_meter=*/false);
                    write_frame(r);
                });
        }
        if (!g_.quiet)
            std::fprintf(stderr, "pyre render: peak memory %s (measured: VmHWM)\n",
                         format_bytes(peak_resident_bytes_of_this_process()).c_str());
        return failures_.exit_code(plan_.todo.frames.size());
    }

  private:
    template <typename Body>
    void attempt(const FramePaths& frame, Body body) {
        failures_.attempt(frame.frame, body);
    }

    struct Rendered {
        const FramePaths* frame;
        Image image;
        RenderStats stats;
        double load_s;
        std::string layout;                // the medium's: "dense" or "sparse", and its memory
        ImageMetadata meta;                // all but the exposure's
        std::optional<std::string> walls;  // the room lit, when there are walls
    };

    bool walls_on() const { return plan_.settings.walls.method != WallMethod::None; }

    // A frame's medium through pyre's own VDB decoder (a file written to a stream or in
    // another format version goes through OpenVDB, and render says so); the first one
    // sets the sequence's camera.
    GridMedium load(const FramePaths& frame) {
        std::string through_openvdb;
        GridMedium medium = GridMedium::load(frame.input, plan_.medium, &read_medium_with_openvdb, &through_openvdb);
        if (!through_openvdb.empty() && !g_.quiet)
            std::fprintf(stderr, "pyre render: %s: %s, read through OpenVDB\n", frame.input.c_str(),
                         through_openvdb.c_str());
        if (!camera_) {
            camera_ = sequence_camera(o_, medium, walls_on());
            if (!g_.quiet)
                std::fprintf(stderr, "pyre render: about %s of memory at peak (estimated)\n",
                             format_bytes(plan_.medium.held_bytes + medium.load_peak_bytes()).c_str());
        }
        return medium;
    }

    // plan.todo[i], its metadata with its key.
    Rendered render_frame(std::size_t i, bool add_to_meter) {
        const FramePaths& frame = plan_.todo.frames[i];
        const auto load_start = std::chrono::steady_clock::now();
        const GridMedium medium = load(frame);
        const double load_s = seconds_since(load_start);
        const WallRoom room = wall_room(medium);
        if (add_to_meter) meter_frame(meter_, plan_, o_, medium, frame.input, *camera_);
        const FrameColour colour = frame_colour(plan_, o_, medium, frame.input);
        const long tiles = static_cast<long>((o_.width + colour.settings.tile_px - 1) / colour.settings.tile_px) *
                           ((o_.height + colour.settings.tile_px - 1) / colour.settings.tile_px);
        Progress progress(fmt::format("render {}", fs::path(frame.output).filename().string()), tiles, g_.quiet);
        RenderStats stats;
        Image image = render_in_space(medium, *camera_, colour, &stats, [&](long, long) { progress.advance(1); });
        progress.finish();
        // EXR: the raw integral, times 2^EV only for an explicit --exposure EV.
        if (plan_.kind == OutputKind::Exr && plan_.exposure_EV) {
            const float gain = static_cast<float>(std::exp2(*plan_.exposure_EV));
            for (float& v : image.pixels) v *= gain;
        }
        std::optional<std::string> walls;
        if (walls_on())
            walls = describe_wall_room(room) + (room.from_domain ? "" : " (the file records no simulation domain)");
        ImageMetadata meta = frame_metadata(frame, medium, room, stats);
        if (!plan_.todo.keys[i].empty()) meta.emplace_back(kOutputKeyName, plan_.todo.keys[i]);
        std::string layout = std::string(name_of(kMediumLayoutNames, medium.layout())) + " " +
                             format_bytes(medium.stored_bytes());
        return Rendered{&frame, std::move(image), stats, load_s, std::move(layout), std::move(meta), std::move(walls)};
    }

    // What the image records of how it was made (all but the exposure, set at writing).
    ImageMetadata frame_metadata(const FramePaths& frame, const GridMedium& medium, const WallRoom& room,
                                 const RenderStats& stats) const {
        return {
            {"pyre:version", version_string()},
            {"pyre:source", frame.input},
            {"pyre:camera_eye", vec_str(camera_->eye())},
            {"pyre:camera_look_at", vec_str(camera_->look_at())},
            {"pyre:camera_up", vec_str(camera_->up_hint())},
            {"pyre:camera_hfov_deg", fmt::format("{:.9g}", camera_->hfov_deg())},
            {"pyre:step_m", fmt::format("{:.9g}", stats.step_m)},
            {"pyre:quadrature", name_of(kQuadratureNames, o_.quadrature)},
            {"pyre:mode", name_of(kMediumModeNames, o_.mode)},
            {"pyre:medium_layout", name_of(kMediumLayoutNames, medium.layout())},
            {"pyre:bands", medium.mode() == MediumMode::Spectral
                               ? fmt::format("{} over {}-{} nm", medium.bands().count,
                                             medium.bands().lambda_min_nm, medium.bands().lambda_max_nm)
                               : std::string("rgb")},
            {"pyre:walls", name_of(kWallMethodNames, o_.walls)},
            {"pyre:wall_box", walls_on() ? describe_wall_room(room) : std::string("none")},
            {"pyre:sigma_a_per_density", fmt::format("{:.9g}", medium.sigma_a_per_density())},
            {"pyre:samples", fmt::format("{}", stats.samples)},
            {"pyre:ocio_config", plan_.pipeline->description()},
        };
    }

    void write_frame(Rendered& r) {
        const double exposure_EV =
            plan_.kind == OutputKind::Png ? *png_exposure_EV_ : plan_.exposure_EV.value_or(0.0);
        r.meta.emplace_back("pyre:exposure_EV", fmt::format("{:.9g}", exposure_EV));
        r.meta.emplace_back("pyre:exposure",
                            auto_exposure_ ? fmt::format("auto: emission-weighted mean luminance {:.9g} of {} "
                                                         "frame(s) shown at Y = {}", metered_mean_Y_,
                                                         plan_.farm.sequence.size(), auto_exposure_target_Y)
                                           : std::string(plan_.exposure_EV ? "given" : "none (raw)"));
        const auto write_start = std::chrono::steady_clock::now();
        if (plan_.kind == OutputKind::Exr)
            write_exr(r.frame->output, r.image, r.meta, o_.half ? ExrPixel::Half : ExrPixel::Float);
        else
            write_display_png(r.frame->output, r.image, *plan_.pipeline, plan_.display, plan_.view, exposure_EV,
                              r.meta);
        if (!g_.quiet)
            std::fprintf(stderr,
                         "pyre render: %s (%dx%d, %s, %s, step %.4g m, %.3g M samples; load %.3f s, "
                         "march %.3f s, write %.3f s)\n",
                         r.frame->output.c_str(), r.image.width, r.image.height, name_of(kMediumModeNames, o_.mode),
                         r.layout.c_str(), r.stats.step_m, double(r.stats.samples) / 1e6, r.load_s, r.stats.seconds,
                         seconds_since(write_start));
        if (!g_.quiet && r.walls)
            std::fprintf(stderr, "pyre render: walls (%s) on the %s\n", name_of(kWallMethodNames, o_.walls),
                         r.walls->c_str());
    }

    void set_metered_exposure() {
        png_exposure_EV_ = meter_.exposure_EV().value_or(0.0);
        metered_mean_Y_ = meter_.weighted_mean_luminance();
        metered_ = true;
        if (!o_.farm.survey.empty())
            write_survey(o_.farm.survey, survey_key_,
                         {{"exposure_EV", exact_number(*png_exposure_EV_)},
                          {"weighted_mean_luminance", exact_number(metered_mean_Y_)}});
        if (!g_.quiet)
            std::fprintf(stderr,
                         "pyre render: exposure auto: %.4f EV (emission-weighted mean luminance %.6g over %zu "
                         "frame(s)%s)\n",
                         *png_exposure_EV_, meter_.weighted_mean_luminance(), plan_.farm.sequence.size(),
                         meter_.exposure_EV() ? "" : "; nothing emits: 0 EV");
    }

    const RenderOptions& o_;
    const GlobalOptions& g_;
    Plan& plan_;
    bool auto_exposure_ = false;
    bool metered_ = false;  // the exposure is known (metered, or read from --survey)
    double metered_mean_Y_ = 0.0;
    bool hold_images_ = false;
    std::optional<Camera> camera_;
    ExposureMeter meter_;
    std::optional<double> png_exposure_EV_;
    std::string survey_key_;  // what a --survey file must record to be used
    FrameFailures failures_{"render", plan_.farm};
};

// The key of each frame of a task: the options and the inputs its pixels depend on (its
// own; the range's first, which places the camera; every frame of the range when they
// share a metered exposure).
std::vector<std::string> frame_keys(const Plan& plan, const std::string& options) {
    if (!plan.farm.pattern) return std::vector<std::string>(plan.farm.task.size());  // one file: never skipped
    InputHashes inputs;
    const bool metered = plan.kind == OutputKind::Png && !plan.exposure_EV;
    std::vector<std::string> keys;
    for (const FramePaths& f : plan.farm.task) {
        OutputKey key;
        key.add("command", "render").add("version", version_string()).add("ocio", plan.pipeline->description());
        key.add("options", options).add("input", inputs.of(f.input)).add("camera", inputs.of(plan.farm.sequence.front().input));
        if (metered)
            for (const FramePaths& g : plan.farm.sequence) key.add("metered", inputs.of(g.input));
        keys.push_back(key.hex());
    }
    return keys;
}

// The key an EXR or PNG records; reading it decodes the whole image, so a file cut
// short is made again.
std::optional<std::string> recorded_image_key(const std::string& path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) return std::nullopt;
    ImageMetadata meta;
    read_rgb_image(path, &meta);
    for (const auto& [name, value] : meta)
        if (name == kOutputKeyName) return value;
    return std::nullopt;
}

// What a --survey file's exposure was metered from: the options and every frame of the
// range.
std::string survey_key(const Plan& plan, const std::string& options) {
    InputHashes inputs;
    OutputKey key;
    key.add("command", "render survey").add("version", version_string()).add("ocio", plan.pipeline->description());
    key.add("options", options);
    for (const FramePaths& f : plan.farm.sequence) key.add("metered", inputs.of(f.input));
    return key.hex();
}

int run_render(const RenderOptions& o, const GlobalOptions& g, const CLI::App& cmd) {
    Plan plan = make_plan(o, g);
    const std::string options = options_fingerprint(cmd, {"input", "--output"});
    if (!o.farm.survey_only) {
        plan.todo = frames_to_make(plan.farm, frame_keys(plan, options), o.farm, recorded_image_key, "render", g.quiet);
        if (o.farm.pending) return print_pending(plan.farm, plan.todo);
        if (plan.todo.frames.empty()) return 0;
    }
    // The image, its encoding and the decoder's node buffers, on huge pages already
    // faulted in, for the worker threads too: here a fresh 4 KiB page costs 5-13 µs the
    // first time it is touched, and these buffers alone span ~3000 of them at 512x512.
    detail::share_one_malloc_arena();
    // Float RGBA pixels and their half-float encoding, plus 4 MiB, all faulted in.
    const std::size_t pixels = std::size_t(o.width) * std::size_t(o.height);
    const std::size_t heap_bytes = pixels * 4 * (sizeof(float) + 2) + (std::size_t(4) << 20);
    const detail::HeapReservation heap(heap_bytes, heap_bytes);
    return SequenceRender(o, g, plan, o.farm.survey.empty() ? std::string() : survey_key(plan, options)).run();
}

}  // namespace

CommandRun add_render_command(CLI::App& app, const GlobalOptions& global) {
    auto o = std::make_shared<RenderOptions>();
    CLI::App* cmd = app.add_subcommand(
        "render", "Render a VDB with the ray marcher of Nilsson & Kinner 2013 (EXR or PNG)");
    cmd->add_option("input", o->input, "Input .vdb or frame pattern (fire.####.vdb)")->required();
    cmd->add_option("-o,--output", o->output, "Output .exr (raw float) or .png (display view, tone mapped)")->required();
    cmd->add_option("--frames", o->frames, "Frame range A-B for frame patterns");
    cmd->add_option("--width", o->width, "Image width in pixels")->capture_default_str();
    cmd->add_option("--height", o->height, "Image height in pixels")->capture_default_str();
    cmd->add_option("--eye", o->eye, "Camera position X,Y,Z (m); default frames the volume from +z");
    cmd->add_option("--look-at", o->look_at, "Point looked at X,Y,Z (default: the volume's centre)");
    cmd->add_option("--up", o->up, "Up vector X,Y,Z (need not be orthogonal)")->capture_default_str();
    cmd->add_option("--fov", o->fov_deg, "Horizontal field of view over the full width (degrees)")->capture_default_str();
    cmd->add_option("--step", o->step_m, "Ray-march step in metres (default: half a voxel)")
        ->check(cli::PositiveNumber);
    cmd->add_option("--sigma-a-per-density", o->sigma_a_per_density,
                    "sigma_a = density x this (1/m); default: file metadata, else 1 (absorption only)")
        ->check(cli::NonNegativeNumber);
    cmd->add_option("--quadrature", o->quadrature, "exact (per step) or eq5 (the report's literal Eq. 5)")
        ->transform(cli::enum_names(kQuadratureNames))
        ->default_str(name_of(kQuadratureNames, o->quadrature));
    cmd->add_option("--order", o->order, "front-to-back or back-to-front (Eq. 5 as written)")
        ->transform(cli::enum_names(kMarchOrderNames))
        ->default_str(name_of(kMarchOrderNames, o->order));
    cmd->add_option("--mode", o->mode, "rgb (baked emission) or spectral (bands or temperature)")
        ->transform(cli::enum_names(kMediumModeNames))
        ->default_str(name_of(kMediumModeNames, o->mode));
    cmd->add_option("--medium", o->layout,
                    "How the volume is held: dense (the whole box), sparse (8^3 bricks where it is non-zero) "
                    "or auto (dense unless it needs over twice the bricks' memory); the images are the same")
        ->transform(cli::enum_names(kMediumLayoutNames))
        ->default_str(name_of(kMediumLayoutNames, o->layout));
    cmd->add_option("--wavelengths", o->wavelengths, "Spectral bands: N, A-B (nm) or A-B:N")->capture_default_str();
    cmd->add_option("--walls", o->walls, "Fire-lit walls: none, exact, mean-point or tree")
        ->transform(cli::enum_names(kWallMethodNames))
        ->default_str(name_of(kWallMethodNames, o->walls));
    cmd->add_option("--wall-faces", o->wall_faces, "Walls lit: floor, ceiling, sides, all (comma list)")
        ->capture_default_str();
    cmd->add_option("--wall-albedo", o->wall_albedo, "Lambertian albedo of the walls (0-1)")
        ->check(cli::number_in(0.0, 1.0))
        ->capture_default_str();
    cmd->add_option("--wall-opening", o->wall_opening, "tree walls: opening size/distance (smaller = exact-er)")
        ->check(cli::number_in(0.0, 2.0, /*open=*/true))
        ->capture_default_str();
    cmd->add_flag("--wall-attenuate", o->wall_attenuate,
                  "exact walls: attenuate the fire's light through the medium on its way to the walls");
    cmd->add_option("--exposure", o->exposure,
                    "Exposure: EV, or auto = one for the whole sequence, the emission-weighted mean "
                    "luminance sum(Y^2)/sum(Y) of every frame (128 px previews) shown at display white "
                    "(Y = 1). auto applies to PNG only: EXR stays raw unless EV is given")
        ->capture_default_str();
    cmd->add_option("--exposure-memory", o->exposure_memory_MiB,
                    "auto exposure: hold a sequence's frames in memory up to this many MiB until it is "
                    "metered; beyond, a metering pass loads every frame first (0: always)")
        ->capture_default_str()->check(cli::NonNegativeNumber);
    cmd->add_option("--display", o->display, "OCIO display for PNG (default: the config's)");
    cmd->add_option("--view", o->view,
                    "OCIO view for PNG (default: 'Tone mapped', a hue-preserving soft clip, when the "
                    "display has it, else the display's default)");
    cmd->add_option("--colorspace", o->colour_space, "Spectral mode: output colour space (default: scene_linear)");
    cmd->add_option("--source-space", o->source_space,
                    "RGB mode: the colour space of this OCIO config that the file's emission is in (default: the "
                    "file's, converted through the interchange roles when it belongs to another config)");
    cmd->add_flag("--jitter", o->jitter, "Seeded per-pixel jitter of the step lattice (removes banding)");
    cmd->add_option("--seed", o->seed, "Jitter seed (an integer in [0, 2^64))")
        ->check(cli::number_in(0.0, 18446744073709551615.0))
        ->capture_default_str();
    cmd->add_option("--min-transmittance", o->min_transmittance, "Stop marching below this (0: never)")
        ->capture_default_str()->check(CLI::Range(0.0, 0.999));
    cmd->add_option("--ambient-sigma-a", o->ambient_sigma_a,
                    "Homogeneous absorber between the eye and the volume (1/m)")->check(cli::NonNegativeNumber);
    cmd->add_flag("--no-skip-empty", o->no_skip, "March empty space too (same image, more samples)");
    cmd->add_flag("--half", o->half,
                  "EXR of 16-bit half floats, as POV-Ray and most renderers write (default 32-bit)");
    cmd->add_option("--emission-grid", o->emission_grid, "rgb emission grid (vec3s)")->capture_default_str();
    cmd->add_option("--density-grid", o->density_grid, "Density grid (float)")->capture_default_str();
    cmd->add_option("--temperature-grid", o->temperature_grid, "Temperature grid, K (spectral)")->capture_default_str();
    cmd->add_option("--emission-core-grid", o->emission_core_grid,
                    "Chemiluminescence grid (vec3s) folded in at load: added to emission (rgb), spread "
                    "over the bands (spectral from temperature); band grids already hold it")
        ->capture_default_str();
    cmd->add_flag("--no-emission-core", o->no_emission_core, "Leave the chemiluminescence grid out");
    add_farm_options(cmd, o->farm);
    add_survey_options(cmd, o->farm, "a PNG sequence's metered exposure");
    return [o, cmd, &global]() -> int {
        o->density_grid_given = cmd->count("--density-grid") > 0;
        o->emission_core_grid_given = cmd->count("--emission-core-grid") > 0;
        return run_render(*o, global, *cmd);
    };
}

}  // namespace pyre::cli
