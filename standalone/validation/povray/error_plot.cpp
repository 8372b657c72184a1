#include "validation/povray/error_plot.hpp"

#include "pyre/core/error.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace pyre::povray {

namespace {

// Labels in DejaVu Sans (Debian's fonts-dejavu-core), rasterised by FreeType.
constexpr const char* kFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
constexpr int kFontPixels = 15;

class Font {
public:
    Font() {
        if (FT_Init_FreeType(&library_) != 0)
            throw Error(ErrorKind::External, "error_vs_step plot: FreeType cannot start");
        if (FT_New_Face(library_, kFontPath, 0, &face_) != 0) {
            FT_Done_FreeType(library_);
            throw Error(ErrorKind::External, std::string("error_vs_step plot: cannot read the font ") + kFontPath +
                                                 " (apt-get install fonts-dejavu-core, or scripts/install-deps.sh)");
        }
        FT_Set_Pixel_Sizes(face_, 0, kFontPixels);
    }
    ~Font() {
        FT_Done_Face(face_);
        FT_Done_FreeType(library_);
    }
    Font(const Font&) = delete;
    Font& operator=(const Font&) = delete;

    // Calls plot(x, y, coverage 0-255) for each pixel of `s` with its baseline's left
    // end at (x, y); returns the advance (width) in pixels.
    template <typename Plot>
    int draw(int x, int y, const std::string& s, Plot&& plot) const {
        int pen = x;
        for (const unsigned char c : s) {
            if (FT_Load_Char(face_, c, FT_LOAD_RENDER) != 0) continue;
            const FT_GlyphSlot g = face_->glyph;
            for (unsigned r = 0; r < g->bitmap.rows; ++r)
                for (unsigned col = 0; col < g->bitmap.width; ++col)
                    plot(pen + g->bitmap_left + int(col), y - g->bitmap_top + int(r),
                         g->bitmap.buffer[r * unsigned(std::abs(g->bitmap.pitch)) + col]);
            pen += int(g->advance.x >> 6);
        }
        return pen - x;
    }
    int width(const std::string& s) const {
        return draw(0, 0, s, [](int, int, unsigned char) {});
    }

private:
    FT_Library library_ = nullptr;
    FT_Face face_ = nullptr;
};

struct Canvas {
    Rgb8Image& img;
    const Font& font;
    void set(int x, int y, const std::uint8_t* rgb) const {
        if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
        std::memcpy(&img.pixels[3 * (std::size_t(y) * img.width + x)], rgb, 3);
    }
    void rect(int x0, int y0, int x1, int y1, const std::uint8_t* rgb) const {
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) set(x, y, rgb);
    }
    // Bresenham; `dash` > 0 draws dash-long segments with equal gaps.
    void line(int x0, int y0, int x1, int y1, const std::uint8_t* rgb, int width = 1, int dash = 0) const {
        const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0);
        const int sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1;
        int err = dx + dy, n = 0;
        for (;;) {
            if (dash <= 0 || (n / dash) % 2 == 0) rect(x0 - width / 2, y0 - width / 2, x0 + (width - 1) / 2, y0 + (width - 1) / 2, rgb);
            ++n;
            if (x0 == x1 && y0 == y1) break;
            const int e2 = 2 * err;
            if (e2 >= dy) err += dy, x0 += sx;
            if (e2 <= dx) err += dx, y0 += sy;
        }
    }
    // Text with its top-left at (x, y) (its baseline a font size lower), blended by
    // the glyphs' coverage.
    void text(int x, int y, const std::string& s, const std::uint8_t* rgb) const {
        font.draw(x, y + kFontPixels - 3, s, [&](int px, int py, unsigned char coverage) {
            if (px < 0 || py < 0 || px >= img.width || py >= img.height || coverage == 0) return;
            std::uint8_t* p = &img.pixels[3 * (std::size_t(py) * img.width + px)];
            for (int k = 0; k < 3; ++k) p[k] = std::uint8_t((p[k] * (255 - coverage) + rgb[k] * coverage + 127) / 255);
        });
    }
    int text_width(const std::string& s) const { return font.width(s); }
};

std::string format_number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

}  // namespace

Rgb8Image plot_error_vs_step(const std::vector<StepError>& points, double tolerance_relative,
                             const std::string& title) {
    Rgb8Image img;
    img.width = 560;
    img.height = 380;
    img.pixels.assign(std::size_t(img.width) * img.height * 3, 255);
    const Font font;
    const Canvas cv{img, font};
    const std::uint8_t black[3] = {0, 0, 0}, grid[3] = {220, 220, 220}, grey[3] = {120, 120, 120};
    const std::uint8_t orange[3] = {230, 110, 0}, blue[3] = {30, 90, 200};

    const int left = 90, right = img.width - 20, top = 62, bottom = img.height - 64;
    cv.text((img.width - cv.text_width(title)) / 2, 10, title, black);

    // Axes ranges: x = log2(step), largest step on the left; y = log10(error %).
    double smin = 1e300, smax = 0.0, emin = 1e300, emax = 0.0;
    for (const auto& p : points) {
        smin = std::min(smin, p.step_voxels);
        smax = std::max(smax, p.step_voxels);
        for (double e : {p.mean_relative, p.max_relative})
            if (e > 0.0) emin = std::min(emin, 100.0 * e), emax = std::max(emax, 100.0 * e);
    }
    if (tolerance_relative > 0.0)
        emin = std::min(emin, 100.0 * tolerance_relative), emax = std::max(emax, 100.0 * tolerance_relative);
    if (!(smax > 0.0)) smin = 0.25, smax = 2.0;
    if (!(emax > 0.0)) emin = 0.01, emax = 1.0;
    const double xlo = std::log2(smax) + 0.25, xhi = std::log2(smin) - 0.25;  // reversed
    const double ylo = std::floor(std::log10(emin)), yhi = std::max(ylo + 1.0, std::ceil(std::log10(emax)));
    const auto px = [&](double step) {
        return int(std::lround(left + (std::log2(step) - xlo) / (xhi - xlo) * (right - left)));
    };
    const auto py = [&](double e_percent) {
        const double l = e_percent > 0.0 ? std::log10(e_percent) : ylo;
        return int(std::lround(bottom - (std::clamp(l, ylo, yhi) - ylo) / (yhi - ylo) * (bottom - top)));
    };

    // Grid and ticks: decades on y, the measured steps on x.
    for (double d = ylo; d <= yhi + 1e-9; d += 1.0) {
        const int y = py(std::pow(10.0, d));
        cv.line(left, y, right, y, grid);
        const std::string label = format_number(std::pow(10.0, d)) + "%";
        cv.text(left - 8 - cv.text_width(label), y - 7, label, black);
    }
    for (const auto& p : points) {
        const int x = px(p.step_voxels);
        cv.line(x, top, x, bottom, grid);
        const std::string label = format_number(p.step_voxels);
        cv.text(x - cv.text_width(label) / 2, bottom + 8, label, black);
    }
    cv.line(left, top, left, bottom, black, 2);
    cv.line(left, bottom, right, bottom, black, 2);
    const std::string xlabel = "pyre step (voxels)";
    cv.text((left + right - cv.text_width(xlabel)) / 2, bottom + 32, xlabel, black);
    cv.text(8, top - 28, "relative error", black);

    if (tolerance_relative > 0.0) {
        const int y = py(100.0 * tolerance_relative);
        cv.line(left, y, right, y, grey, 2, 8);
        cv.text(right - cv.text_width("tolerance"), y - 18, "tolerance", grey);
    }
    // Series: lines between consecutive points, then markers.
    for (int series = 0; series < 2; ++series) {
        const std::uint8_t* colour = series == 0 ? orange : blue;
        const auto value = [&](const StepError& p) { return 100.0 * (series == 0 ? p.mean_relative : p.max_relative); };
        for (std::size_t i = 1; i < points.size(); ++i)
            cv.line(px(points[i - 1].step_voxels), py(value(points[i - 1])), px(points[i].step_voxels),
                    py(value(points[i])), colour, 2);
        for (const auto& p : points) {
            const int x = px(p.step_voxels), y = py(value(p));
            if (series == 0) {
                cv.rect(x - 5, y - 5, x + 5, y + 5, colour);
            } else {
                for (int d = -6; d <= 6; ++d) cv.line(x - (6 - std::abs(d)), y + d, x + (6 - std::abs(d)), y + d, colour);
            }
        }
    }
    // Legend.
    cv.rect(right - 150, top + 10, right - 140, top + 20, orange);
    cv.text(right - 130, top + 9, "mean", black);
    for (int d = -6; d <= 6; ++d)
        cv.line(right - 145 - (6 - std::abs(d)), top + 40 + d, right - 145 + (6 - std::abs(d)), top + 40 + d, blue);
    cv.text(right - 130, top + 34, "max", black);
    return img;
}

}  // namespace pyre::povray
