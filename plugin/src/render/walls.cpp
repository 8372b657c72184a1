#include "pyre/render/walls.hpp"

#include "pyre/core/constants.hpp"
#include "pyre/core/error.hpp"
#include "pyre/core/invalid_parameter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace pyre {

WallRoom wall_room(const GridMedium& medium) {
    const Box& active = medium.bounds();
    if (!medium.domain_box()) return WallRoom{active, false};
    const Box& domain = *medium.domain_box();
    Box box;
    for (int a = 0; a < 3; ++a) {
        box.lo[a] = std::min(domain.lo[a], active.lo[a]);
        box.hi[a] = std::max(domain.hi[a], active.hi[a]);
    }
    return WallRoom{box, true};
}

std::string describe_wall_room(const WallRoom& room) {
    char text[160];
    std::snprintf(text, sizeof text, "%s (%.4g, %.4g, %.4g)-(%.4g, %.4g, %.4g) m",
                  room.from_domain ? "simulation domain" : "active box", room.box.lo.x, room.box.lo.y,
                  room.box.lo.z, room.box.hi.x, room.box.hi.y, room.box.hi.z);
    return text;
}

// Emitters as structure of arrays; an octree over them for the Tree method.
struct WallLighting::Impl {
    int ne = 0;
    std::vector<float> x, y, z;  // emitter positions (world, m)
    std::vector<float> I;        // intensity per emitter and channel (ne per emitter)
    // Mean-point: total intensity and its centroid per channel.
    std::vector<double> total;            // ne
    std::vector<double> cx, cy, cz;       // ne
    // Octree nodes: children, emitter range (leaves), size, per-channel totals/centroids.
    struct Node {
        int first_child = -1;  // index of 8 consecutive children, -1 for a leaf
        int begin = 0, end = 0;
        float size = 0.0f;
        float gx = 0.0f, gy = 0.0f, gz = 0.0f;  // centroid of all channels together
    };
    std::vector<Node> nodes;
    std::vector<int> children;  // 8 node ids per inner node, at Node::first_child
    std::vector<float> node_I;                      // ne per node
    std::vector<float> node_cx, node_cy, node_cz;  // ne per node
    float opening = 0.25f;

    int build(std::vector<int>& order, int begin, int end, float lo[3], float size, int depth);
    void exact(int begin, int end, const float p[3], const float n[3], double* E) const;
    // Exact sum with each term weighted by the transmittance from emitter to p.
    void exact_attenuated(const GridMedium& medium, double step_m, const float p[3],
                          const float n[3], double* E) const;
    void tree(int node, const float p[3], const float n[3], double* E) const;
};

namespace {
constexpr int leaf_emitters = 8;
}

int WallLighting::Impl::build(std::vector<int>& order, int begin, int end, float lo[3],
                              float size, int depth) {
    const int id = static_cast<int>(nodes.size());
    nodes.push_back(Node{});
    nodes[id].begin = begin;
    nodes[id].end = end;
    nodes[id].size = size;
    // Per-channel totals and centroids.
    double gx = 0, gy = 0, gz = 0, gw = 0;
    std::vector<double> tot(ne, 0.0), sx(ne, 0.0), sy(ne, 0.0), sz(ne, 0.0);
    for (int k = begin; k < end; ++k)
        for (int c = 0; c < ne; ++c) {
            const double w = I[static_cast<std::size_t>(k) * ne + c];
            tot[c] += w;
            sx[c] += w * double(x[k]);
            sy[c] += w * double(y[k]);
            sz[c] += w * double(z[k]);
        }
    for (int c = 0; c < ne; ++c) {
        gx += sx[c]; gy += sy[c]; gz += sz[c]; gw += tot[c];
    }
    const std::size_t base = static_cast<std::size_t>(id) * ne;
    node_I.resize(base + ne);
    node_cx.resize(base + ne);
    node_cy.resize(base + ne);
    node_cz.resize(base + ne);
    const double mx = double(lo[0] + 0.5f * size), my = double(lo[1] + 0.5f * size),
                 mz = double(lo[2] + 0.5f * size);
    for (int c = 0; c < ne; ++c) {
        node_I[base + c] = static_cast<float>(tot[c]);
        node_cx[base + c] = static_cast<float>(tot[c] != 0.0 ? sx[c] / tot[c] : mx);
        node_cy[base + c] = static_cast<float>(tot[c] != 0.0 ? sy[c] / tot[c] : my);
        node_cz[base + c] = static_cast<float>(tot[c] != 0.0 ? sz[c] / tot[c] : mz);
    }
    nodes[id].gx = static_cast<float>(gw != 0.0 ? gx / gw : mx);
    nodes[id].gy = static_cast<float>(gw != 0.0 ? gy / gw : my);
    nodes[id].gz = static_cast<float>(gw != 0.0 ? gz / gw : mz);
    if (end - begin <= leaf_emitters || depth > 20) return id;
    // Split into octants (emitters are reordered in place; x/y/z/I follow `order`).
    const float half = 0.5f * size;
    const float mid[3] = {lo[0] + half, lo[1] + half, lo[2] + half};
    std::vector<int> bucket[8];
    for (int k = begin; k < end; ++k) {
        const int o = (x[k] >= mid[0] ? 1 : 0) | (y[k] >= mid[1] ? 2 : 0) | (z[k] >= mid[2] ? 4 : 0);
        bucket[o].push_back(k);
    }
    // Permute emitters of [begin, end) into octant order.
    std::vector<float> nx, ny, nz, nI;
    std::vector<int> norder;
    for (auto& b : bucket)
        for (int k : b) {
            nx.push_back(x[k]); ny.push_back(y[k]); nz.push_back(z[k]);
            norder.push_back(order[k]);
            for (int c = 0; c < ne; ++c) nI.push_back(I[static_cast<std::size_t>(k) * ne + c]);
        }
    std::copy(nx.begin(), nx.end(), x.begin() + begin);
    std::copy(ny.begin(), ny.end(), y.begin() + begin);
    std::copy(nz.begin(), nz.end(), z.begin() + begin);
    std::copy(norder.begin(), norder.end(), order.begin() + begin);
    std::copy(nI.begin(), nI.end(), I.begin() + static_cast<std::ptrdiff_t>(begin) * ne);
    // Reserve the 8 child slots contiguously, then fill them.
    int start = begin;
    std::vector<std::pair<int, int>> ranges;
    for (auto& b : bucket) {
        ranges.push_back({start, start + static_cast<int>(b.size())});
        start += static_cast<int>(b.size());
    }
    // Children are built depth first; record their ids for the parent.
    std::vector<int> child_ids(8);
    for (int o = 0; o < 8; ++o) {
        float clo[3] = {o & 1 ? mid[0] : lo[0], o & 2 ? mid[1] : lo[1], o & 4 ? mid[2] : lo[2]};
        child_ids[o] = build(order, ranges[o].first, ranges[o].second, clo, half, depth + 1);
    }
    // Children are not contiguous after depth-first building: store them as a list.
    nodes[id].first_child = static_cast<int>(children.size());
    for (int o = 0; o < 8; ++o) children.push_back(child_ids[o]);
    return id;
}

void WallLighting::Impl::exact(int begin, int end, const float p[3], const float n[3],
                               double* E) const {
    for (int k = begin; k < end; ++k) {
        const float dx = x[k] - p[0], dy = y[k] - p[1], dz = z[k] - p[2];
        const float r2 = dx * dx + dy * dy + dz * dz;
        const float cosr = n[0] * dx + n[1] * dy + n[2] * dz;  // r·cosθ
        if (!(cosr > 0.0f)) continue;
        // E += I·cosθ/r² = I·(r·cosθ)/r³.
        const float w = cosr / (r2 * std::sqrt(r2));
        const float* Ik = I.data() + static_cast<std::size_t>(k) * ne;
        for (int c = 0; c < ne; ++c) E[c] += static_cast<double>(w * Ik[c]);
    }
}

void WallLighting::Impl::exact_attenuated(const GridMedium& medium, double step_m,
                                          const float p[3], const float n[3], double* E) const {
    std::vector<float> sample(static_cast<std::size_t>(medium.channel_count()));
    for (std::size_t k = 0; k < x.size(); ++k) {
        const double px = p[0], py = p[1], pz = p[2];
        const double dx = double(x[k]) - px, dy = double(y[k]) - py, dz = double(z[k]) - pz;
        const double r2 = dx * dx + dy * dy + dz * dz;
        const double cosr = double(n[0]) * dx + double(n[1]) * dy + double(n[2]) * dz;
        if (!(cosr > 0.0)) continue;
        const double r = std::sqrt(r2);
        // Optical depth τ = ∫σa ds from the wall point to the emitter (midpoint rule).
        const int steps = std::max(1, static_cast<int>(std::ceil(r / step_m)));
        const double ds = r / steps;
        double tau = 0.0;
        for (int s = 0; s < steps; ++s) {
            const double f = (s + 0.5) / steps;
            medium.sample(Vec3(px + f * dx, py + f * dy, pz + f * dz), sample.data());
            tau += static_cast<double>(sample[0]) * ds;
        }
        const double w = std::exp(-tau) * cosr / (r2 * r);
        const float* Ik = I.data() + k * static_cast<std::size_t>(ne);
        for (int c = 0; c < ne; ++c) E[c] += w * static_cast<double>(Ik[c]);
    }
}

void WallLighting::Impl::tree(int id, const float p[3], const float n[3], double* E) const {
    const Node& node = nodes[static_cast<std::size_t>(id)];
    if (node.end == node.begin) return;
    const float dx = node.gx - p[0], dy = node.gy - p[1], dz = node.gz - p[2];
    const float r = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (node.first_child < 0) {
        exact(node.begin, node.end, p, n, E);
        return;
    }
    if (node.size < opening * r) {
        // Far enough: the node's light from its per-channel centroid.
        const std::size_t base = static_cast<std::size_t>(id) * ne;
        for (int c = 0; c < ne; ++c) {
            const float cx = node_cx[base + c] - p[0], cy = node_cy[base + c] - p[1],
                        cz = node_cz[base + c] - p[2];
            const float r2 = cx * cx + cy * cy + cz * cz;
            const float cosr = n[0] * cx + n[1] * cy + n[2] * cz;
            if (cosr > 0.0f) E[c] += static_cast<double>(node_I[base + c] * cosr / (r2 * std::sqrt(r2)));
        }
        return;
    }
    for (int o = 0; o < 8; ++o) tree(children[static_cast<std::size_t>(node.first_child + o)], p, n, E);
}

WallLighting::WallLighting(const GridMedium& medium, const WallSettings& settings)
    : medium_(medium), settings_(settings), room_(wall_room(medium)), impl_(std::make_unique<Impl>()) {
    for (float a : settings.albedo)
        if (!(a >= 0.0f && a <= 1.0f))
            throw InvalidParameter("WallSettings::albedo", "must lie in [0, 1]");
    if (settings.method == WallMethod::Tree && !(settings.tree_opening > 0.0 && settings.tree_opening < 2.0))
        throw InvalidParameter("WallSettings::tree_opening", "must lie in (0, 2)");
    Impl& m = *impl_;
    m.opening = static_cast<float>(settings.tree_opening);
    const DenseLattice& L = medium.lattice();
    m.ne = medium.emission_channel_count();
    const double volume = L.voxel_size_m * L.voxel_size_m * L.voxel_size_m;
    medium.for_each_voxel([&](int xi, int yi, int zi, const float* v) {
        bool emits = false;
        for (int c = 0; c < m.ne; ++c) emits = emits || v[1 + c] > 0.0f;
        if (!emits) return;
        m.x.push_back(static_cast<float>(L.world_origin.x + xi * L.voxel_size_m));
        m.y.push_back(static_cast<float>(L.world_origin.y + yi * L.voxel_size_m));
        m.z.push_back(static_cast<float>(L.world_origin.z + zi * L.voxel_size_m));
        for (int c = 0; c < m.ne; ++c) m.I.push_back(static_cast<float>(double(std::max(0.0f, v[1 + c])) * volume));
    });
    const int count = static_cast<int>(m.x.size());
    m.total.assign(m.ne, 0.0);
    m.cx.assign(m.ne, 0.0);
    m.cy.assign(m.ne, 0.0);
    m.cz.assign(m.ne, 0.0);
    for (int k = 0; k < count; ++k)
        for (int c = 0; c < m.ne; ++c) {
            const double w = m.I[static_cast<std::size_t>(k) * m.ne + c];
            m.total[c] += w;
            m.cx[c] += w * double(m.x[k]);
            m.cy[c] += w * double(m.y[k]);
            m.cz[c] += w * double(m.z[k]);
        }
    for (int c = 0; c < m.ne; ++c)
        if (m.total[c] > 0.0) {
            m.cx[c] /= m.total[c];
            m.cy[c] /= m.total[c];
            m.cz[c] /= m.total[c];
        }
    if (settings.method == WallMethod::Tree && count > 0) {
        const Box& b = medium.bounds();
        const Vec3 e = b.extent();
        float lo[3] = {static_cast<float>(b.lo.x), static_cast<float>(b.lo.y), static_cast<float>(b.lo.z)};
        const float size = static_cast<float>(std::max(e.x, std::max(e.y, e.z)));
        std::vector<int> order(static_cast<std::size_t>(count));
        std::iota(order.begin(), order.end(), 0);
        m.build(order, 0, count, lo, size, 0);
    }
}

WallLighting::~WallLighting() = default;

bool WallLighting::enabled(BoxFace face) const {
    return settings_.method != WallMethod::None && settings_.enabled[static_cast<int>(face)];
}

std::size_t WallLighting::emitter_count() const { return impl_->x.size(); }

void WallLighting::irradiance(BoxFace face, const Vec3& p, float* E_out) const {
    const Impl& m = *impl_;
    float n[3] = {0.0f, 0.0f, 0.0f};
    n[face_axis(face)] = face_is_high(face) ? -1.0f : 1.0f;  // inward normal
    const float pf[3] = {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
    double E[512] = {};
    switch (settings_.method) {
        case WallMethod::None: break;
        case WallMethod::Exact:
            if (settings_.attenuate)
                m.exact_attenuated(medium_, settings_.attenuation_step_m > 0.0
                                                ? settings_.attenuation_step_m
                                                : medium_.auto_step_m(),
                                   pf, n, E);
            else
                m.exact(0, static_cast<int>(m.x.size()), pf, n, E);
            break;
        case WallMethod::MeanPoint:
            for (int c = 0; c < m.ne; ++c) {
                const double dx = m.cx[c] - p.x, dy = m.cy[c] - p.y, dz = m.cz[c] - p.z;
                const double r2 = dx * dx + dy * dy + dz * dz;
                const double cosr = double(n[0]) * dx + double(n[1]) * dy + double(n[2]) * dz;
                if (cosr > 0.0 && r2 > 0.0) E[c] = m.total[c] * cosr / (r2 * std::sqrt(r2));
            }
            break;
        case WallMethod::Tree:
            if (!m.nodes.empty()) m.tree(0, pf, n, E);
            break;
    }
    for (int c = 0; c < m.ne; ++c) E_out[c] = static_cast<float>(E[c]);
}

void WallLighting::radiance(BoxFace face, const Vec3& p, float* L_out) const {
    irradiance(face, p, L_out);
    // Lambertian: L = ρ·E/π.
    const float k = settings_.albedo[static_cast<int>(face)] / static_cast<float>(constants::pi);
    for (int c = 0; c < impl_->ne; ++c) L_out[c] *= k;
}

}  // namespace pyre
