#include "sim/diagnostics.hpp"

#include "sim/sources.hpp"

#include <cmath>
#include <vector>

namespace pyre::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHotAboveAir_K = 100.0;   // "hot gas": T > T_air + 100 K
constexpr double kColdAboveAir_K = 50.0;   // "cold air": T < T_air + 50 K

// Mean temperature of velocity cell (i, j, k) over its r^3 scalar cells.
float cell_temperature_K(const Field3& T_K, int r, int i, int j, int k) {
    if (r == 1) return T_K(i, j, k);
    float sum = 0.0f;
    for (int c = 0; c < r; ++c)
        for (int b = 0; b < r; ++b)
            for (int a = 0; a < r; ++a) sum += T_K(i * r + a, j * r + b, k * r + c);
    return sum / float(r * r * r);
}

Vec3d unit(const Vec3d& v) {
    const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    return l > 0 ? Vec3d{v[0] / l, v[1] / l, v[2] / l} : Vec3d{0.0, 1.0, 0.0};
}

double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

using Point = std::array<double, 3>;

Point lerp_point(const Point& a, const Point& b, double t) {
    return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}

double triangle_area(const Point& a, const Point& b, const Point& c) {
    const Vec3d u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec3d w{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    return 0.5 * std::sqrt(dot(w, w));
}

// Area of the part of triangle (a, b, c) where plane_distance >= 0 (distances da, db, dc).
double clipped_triangle_area(const Point& a, const Point& b, const Point& c, double da, double db, double dc) {
    const Point p[3] = {a, b, c};
    const double d[3] = {da, db, dc};
    Point poly[4];
    int count = 0;
    for (int e = 0; e < 3; ++e) {  // Sutherland-Hodgman against one plane
        const int f = (e + 1) % 3;
        if (d[e] >= 0.0) poly[count++] = p[e];
        if ((d[e] >= 0.0) != (d[f] >= 0.0)) poly[count++] = lerp_point(p[e], p[f], d[e] / (d[e] - d[f]));
    }
    double area = 0.0;
    for (int t = 1; t + 1 < count; ++t) area += triangle_area(poly[0], poly[t], poly[t + 1]);
    return area;
}

// The phi = 0 surface of the linear interpolant on one tetrahedron (a triangle or a
// quadrilateral), its area above the plane (axial >= 0) added to `area`.
void add_tetrahedron_area(const Point* x, const double* phi, const double* axial, double& area) {
    int inside[4], outside[4], ni = 0, no = 0;
    for (int v = 0; v < 4; ++v) (phi[v] > 0.0 ? inside[ni++] : outside[no++]) = v;
    if (ni == 0 || no == 0) return;
    const auto cut = [&](int a, int b, Point& p, double& s) {
        const double t = phi[a] / (phi[a] - phi[b]);
        p = lerp_point(x[a], x[b], t);
        s = axial[a] + t * (axial[b] - axial[a]);
    };
    Point p[4];
    double s[4];
    if (ni == 1 || no == 1) {
        const int lone = ni == 1 ? inside[0] : outside[0];
        const int* others = ni == 1 ? outside : inside;
        for (int e = 0; e < 3; ++e) cut(lone, others[e], p[e], s[e]);
        area += clipped_triangle_area(p[0], p[1], p[2], s[0], s[1], s[2]);
        return;
    }
    cut(inside[0], outside[0], p[0], s[0]);  // a quadrilateral, its corners in cyclic order
    cut(inside[0], outside[1], p[1], s[1]);
    cut(inside[1], outside[1], p[2], s[2]);
    cut(inside[1], outside[0], p[3], s[3]);
    area += clipped_triangle_area(p[0], p[1], p[2], s[0], s[1], s[2]);
    area += clipped_triangle_area(p[0], p[2], p[3], s[0], s[2], s[3]);
}

}  // namespace

GasSpeeds gas_speeds(const FrameFields& f, const Scene& scene) {
    const Dims c = f.phi.dims();
    const int r = f.T_K.dims().nx / c.nx;
    const float hot_K = float(scene.T_air_K + kHotAboveAir_K), cold_K = float(scene.T_air_K + kColdAboveAir_K);
    double hot = 0.0, cold = 0.0;
#pragma omp parallel for schedule(static) reduction(max : hot, cold) if (parallel_worth(c.count()))
    for (int k = 0; k < c.nz; ++k)
        for (int j = 0; j < c.ny; ++j)
            for (int i = 0; i < c.nx; ++i) {
                const Vec3f v = f.u.cell_centred(i, j, k);
                const double speed = std::sqrt(double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2]);
                const float T = cell_temperature_K(f.T_K, r, i, j, k);
                if (T > hot_K) hot = std::max(hot, speed);
                else if (T < cold_K && f.phi(i, j, k) <= 0.0f) cold = std::max(cold, speed);
            }
    return {hot, cold};
}

double luminous_height_m(const FrameFields& f, const Scene& scene) {
    const Dims d = f.T_K.dims();
    constexpr double kGreen_m = 550e-9, kSecondRadiation_m_K = 1.438776877e-2;  // hc/k
    const double luminous_K = 1.0 / (1.0 / scene.T_max_K + std::log(100.0) * kGreen_m / kSecondRadiation_m_K);
    int top = -1;
#pragma omp parallel for schedule(static) reduction(max : top) if (parallel_worth(d.count()))
    for (int k = 0; k < d.nz; ++k)
        // top is the thread's running maximum (OpenMP starts it at INT_MIN): j stops at 0.
        for (int j = d.ny - 1; j >= 0 && j > top; --j)
            for (int i = 0; i < d.nx; ++i)
                if (f.T_K(i, j, k) > float(luminous_K)) {
                    top = std::max(top, j);
                    break;
                }
    return (top + 1) * f.T_K.h_m();
}

double speed_bound_m_per_s(const Scene& scene) {
    double v_f = 0.0;
    for (const FuelSource& s : scene.sources) v_f = std::max(v_f, std::fabs(s.speed_m_per_s));
    const double K = scene.rho_fuel_kg_per_m3 / scene.rho_hot_kg_per_m3 - 1.0;
    const double H = scene.cells[1] * scene.cell_size_m;
    const double fall = 2.0 * std::fabs(scene.buoyancy_alpha_m_per_s2_K) * (scene.T_max_K - scene.T_air_K) * H;
    return v_f + K * scene.flame_speed_m_per_s + std::sqrt(fall);
}

ConeRelations cone_relations(double R, double v_f, double S) {
    return {std::asin(S / v_f), R * std::sqrt(v_f * v_f - S * S) / S, kPi * R * R * v_f / S};
}

CoreShape core_shape(const FrameFields& f, const Scene& scene, const FuelSource& nozzle) {
    CoreShape shape;
    const Field3& phi = f.phi;
    const Dims c = phi.dims();
    const double h = phi.h_m();
    const Vec3d n = unit(nozzle.direction);
    const auto position = [&](int i, int j, int k) {  // cell centre relative to the nozzle centre
        return Vec3d{scene.origin_m[0] + (i + 0.5) * h - nozzle.centre_m[0],
                     scene.origin_m[1] + (j + 0.5) * h - nozzle.centre_m[1],
                     scene.origin_m[2] + (k + 0.5) * h - nozzle.centre_m[2]};
    };
    // The exit plane: half a cell above the highest centre of the cells the nozzle
    // occupies (the solver's own criterion, sources.cpp), or the disc's top face.
    // The exit area: the nozzle's cells whose downstream neighbour along the axis
    // closest to its direction lies outside it, one face each.
    int main_axis = 0;
    for (int a = 1; a < 3; ++a)
        if (std::fabs(n[std::size_t(a)]) > std::fabs(n[std::size_t(main_axis)])) main_axis = a;
    const int downstream = n[std::size_t(main_axis)] > 0 ? 1 : -1;
    const auto inside = [&](int i, int j, int k) {
        const Vec3d d = position(i, j, k);
        const Vec3d x{d[0] + nozzle.centre_m[0], d[1] + nozzle.centre_m[1], d[2] + nozzle.centre_m[2]};
        return source_distance_m(nozzle, x, h) > 0.0f;
    };
    double exit = -1e30;
    int exit_faces = 0;
    for (int k = 0; k < c.nz; ++k)
        for (int j = 0; j < c.ny; ++j)
            for (int i = 0; i < c.nx; ++i) {
                if (!inside(i, j, k)) continue;
                exit = std::max(exit, dot(position(i, j, k), n) + 0.5 * h);
                int q[3] = {i, j, k};
                q[main_axis] += downstream;
                if (q[main_axis] >= 0 && q[main_axis] < c.extent(main_axis) && !inside(q[0], q[1], q[2])) ++exit_faces;
            }
    if (exit < -1e29) return shape;
    shape.exit_area_m2 = exit_faces * h * h * std::fabs(n[std::size_t(main_axis)]);
    // The disc's own top face, where the solver's forcing of phi ends, when it lies
    // above those cells.
    if (nozzle.shape == SourceShape::Disc) exit = std::max(exit, 0.5 * double(kDiscThicknessCells) * h);

    // Height: the first zero crossing of phi going up the axis from the exit plane.
    const auto phi_at = [&](double a) {
        const double x = nozzle.centre_m[0] + a * n[0] - scene.origin_m[0];
        const double y = nozzle.centre_m[1] + a * n[1] - scene.origin_m[1];
        const double z = nozzle.centre_m[2] + a * n[2] - scene.origin_m[2];
        return double(phi.sample(float(x), float(y), float(z)));
    };
    // (It starts half a cell inside the nozzle, where phi > 0 for sure.)
    const double step = h / 16.0;
    double a = exit - 0.5 * h, prev = phi_at(a);
    if (!(prev > 0.0)) return shape;
    const double a_max = exit + 4.0 * c.ny * h;
    for (a += step; a < a_max; a += step) {
        const double p = phi_at(a);
        if (p <= 0.0) {
            shape.height_m = std::max(0.0, a - step + step * prev / (prev - p) - exit);
            break;
        }
        prev = p;
    }
    if (!(shape.height_m > 0.0)) return shape;

    // Cross-sections: the fuel volume per slab of one cell along the axis, a cell
    // counting clamp(1/2 + phi/h, 0, 1) of its volume.
    const int slabs = int(std::ceil(shape.height_m / h)) + 2;
    std::vector<double> section_m2(std::size_t(slabs), 0.0);
    const double max_radius_m = 2.0 * nozzle.radius_m + 2.0 * h;  // other fuel is not this core
    const auto near_axis = [&](const Vec3d& d) { return dot(d, d) - dot(d, n) * dot(d, n) <= max_radius_m * max_radius_m; };
    for (int k = 0; k < c.nz; ++k)
        for (int j = 0; j < c.ny; ++j)
            for (int i = 0; i < c.nx; ++i) {
                const Vec3d d = position(i, j, k);
                const double axial = dot(d, n) - exit;
                if (axial <= 0.0 || !near_axis(d)) continue;
                const int s = int(axial / h);
                if (s < slabs) section_m2[std::size_t(s)] += std::clamp(0.5 + double(phi(i, j, k)) / h, 0.0, 1.0) * h * h;
            }

    // Area: the phi = 0 surface of the piecewise-linear interpolant on the six
    // tetrahedra of each cube of cell centres (marching tetrahedra), above the exit plane.
    static constexpr int kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                        {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    static constexpr int kTetrahedra[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                                              {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
    double area = 0.0;
    for (int k = 0; k + 1 < c.nz; ++k)
        for (int j = 0; j + 1 < c.ny; ++j)
            for (int i = 0; i + 1 < c.nx; ++i) {
                Point x[8];
                double value[8], axial[8];
                int positive = 0;
                for (int v = 0; v < 8; ++v) {
                    const int a = i + kCube[v][0], b = j + kCube[v][1], e = k + kCube[v][2];
                    x[v] = position(a, b, e);
                    value[v] = phi(a, b, e);
                    axial[v] = dot(x[v], n) - exit;
                    positive += value[v] > 0.0;
                }
                if (positive == 0 || positive == 8 || !near_axis(x[6])) continue;
                for (const auto& t : kTetrahedra) {
                    const Point tx[4] = {x[t[0]], x[t[1]], x[t[2]], x[t[3]]};
                    const double tv[4] = {value[t[0]], value[t[1]], value[t[2]], value[t[3]]};
                    const double ta[4] = {axial[t[0]], axial[t[1]], axial[t[2]], axial[t[3]]};
                    add_tetrahedron_area(tx, tv, ta, area);
                }
            }
    shape.area_m2 = area;

    // r(a) = sqrt(section / pi), least squares over the slabs between 20 % and 80 %.
    double sa = 0, sr = 0, saa = 0, sar = 0;
    int count = 0;
    for (int s = 0; s < slabs; ++s) {
        const double mid = (s + 0.5) * h;
        if (mid < 0.2 * shape.height_m || mid > 0.8 * shape.height_m) continue;
        const double radius = std::sqrt(section_m2[std::size_t(s)] / kPi);
        sa += mid;
        sr += radius;
        saa += mid * mid;
        sar += mid * radius;
        ++count;
    }
    if (count < 2) return shape;
    const double slope = (count * sar - sa * sr) / (count * saa - sa * sa);
    shape.half_angle_rad = std::atan(-slope);
    shape.found = true;
    return shape;
}

}  // namespace pyre::sim
