#include "povray/error_plot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace pyre::povray {

namespace {

// 5×7 glyphs, rows top to bottom, '#' lit. Lower-case text is drawn upper-case.
struct Glyph {
    char c;
    const char* rows;  // 35 characters
};
constexpr Glyph kFont[] = {
    {'0', ".###.#...##..###.#.###..##...#.###."}, {'1', "..#...##....#....#....#....#...###."},
    {'2', ".###.#...#....#...#...#...#...#####"}, {'3', "#####...#...#.....#.....##...#.###."},
    {'4', "...#...##..#.#.#..#.#####...#....#."}, {'5', "######....####.....#....##...#.###."},
    {'6', "..##..#...#....####.#...##...#.###."}, {'7', "#####....#...#...#...#....#....#..."},
    {'8', ".###.#...##...#.###.#...##...#.###."}, {'9', ".###.#...##...#.####....#...#..##.."},
    {'A', ".###.#...##...#######...##...##...#"}, {'B', "####.#...##...#####.#...##...#####."},
    {'C', ".###.#...##....#....#....#...#.###."}, {'D', "###..#..#.#...##...##...##..#.###.."},
    {'E', "######....#....####.#....#....#####"}, {'F', "######....#....####.#....#....#...."},
    {'G', ".###.#...##....#.####...##...#.####"}, {'H', "#...##...##...#######...##...##...#"},
    {'I', ".###...#....#....#....#....#...###."}, {'J', "..###...#....#....#....#.#..#..##.."},
    {'K', "#...##..#.#.#..##...#.#..#..#.#...#"}, {'L', "#....#....#....#....#....#....#####"},
    {'M', "#...###.###.#.##.#.##...##...##...#"}, {'N', "#...##...###..##.#.##..###...##...#"},
    {'O', ".###.#...##...##...##...##...#.###."}, {'P', "####.#...##...#####.#....#....#...."},
    {'Q', ".###.#...##...##...##.#.##..#..##.#"}, {'R', "####.#...##...#####.#.#..#..#.#...#"},
    {'S', ".#####....#.....###.....#....#####."}, {'T', "#####..#....#....#....#....#....#.."},
    {'U', "#...##...##...##...##...##...#.###."}, {'V', "#...##...##...##...##...#.#.#...#.."},
    {'W', "#...##...##...##.#.##.#.##.#.#.#.#."}, {'X', "#...##...#.#.#...#...#.#.#...##...#"},
    {'Y', "#...##...#.#.#...#....#....#....#.."}, {'Z', "#####....#...#...#...#...#....#####"},
    {'.', "..........................##...##.."}, {'%', "##...##..#...#...#...#...#..##...##"},
    {'/', ".........#...#...#...#...#........."}, {'-', "...............#####..............."},
    {'(', "...#...#...#....#....#.....#.....#."}, {')', ".#.....#.....#....#....#...#...#..."},
    {':', "......##...##........##...##......."}, {'=', "..........#####.....#####.........."},
    {',', ".....................##....#...#..."}, {'+', ".......#....#..#####..#....#......."},
};

struct Canvas {
    Rgb8Image& img;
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
    // Text with its top-left at (x, y), each font pixel `scale`² screen pixels.
    void text(int x, int y, const std::string& s, const std::uint8_t* rgb, int scale = 2) const {
        for (char ch : s) {
            const char c = char(std::toupper(static_cast<unsigned char>(ch)));
            for (const Glyph& g : kFont)
                if (g.c == c)
                    for (int r = 0; r < 7; ++r)
                        for (int col = 0; col < 5; ++col)
                            if (g.rows[r * 5 + col] == '#')
                                rect(x + col * scale, y + r * scale, x + col * scale + scale - 1,
                                     y + r * scale + scale - 1, rgb);
            x += 6 * scale;
        }
    }
    static int text_width(const std::string& s, int scale = 2) { return int(s.size()) * 6 * scale - scale; }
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
    const Canvas cv{img};
    const std::uint8_t black[3] = {0, 0, 0}, grid[3] = {220, 220, 220}, grey[3] = {120, 120, 120};
    const std::uint8_t orange[3] = {230, 110, 0}, blue[3] = {30, 90, 200};

    const int left = 90, right = img.width - 20, top = 62, bottom = img.height - 64;
    cv.text((img.width - Canvas::text_width(title)) / 2, 10, title, black);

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
        cv.text(left - 8 - Canvas::text_width(label), y - 7, label, black);
    }
    for (const auto& p : points) {
        const int x = px(p.step_voxels);
        cv.line(x, top, x, bottom, grid);
        const std::string label = format_number(p.step_voxels);
        cv.text(x - Canvas::text_width(label) / 2, bottom + 8, label, black);
    }
    cv.line(left, top, left, bottom, black, 2);
    cv.line(left, bottom, right, bottom, black, 2);
    const std::string xlabel = "pyre step (voxels)";
    cv.text((left + right - Canvas::text_width(xlabel)) / 2, bottom + 32, xlabel, black);
    cv.text(8, top - 28, "relative error", black);

    if (tolerance_relative > 0.0) {
        const int y = py(100.0 * tolerance_relative);
        cv.line(left, y, right, y, grey, 2, 8);
        cv.text(right - Canvas::text_width("tolerance"), y - 18, "tolerance", grey);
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
