#pragma once
// The per-voxel stages of GridMedium::from_source that compute emission on the dense
// lattice (channel 0 σa, channels 1..bands emission, `nc` floats a voxel), each callable
// and testable on its own.
#include "pyre/colour/temperature_table.hpp"

#include <cstddef>
#include <vector>

namespace pyre::detail {

// Spectral mode from temperature: emission channels 1..bands of each of `n` voxels =
// σa × Planck per band (Kirchhoff, colour/kirchhoff.hpp) × `scale`, from temperatures
// `T_K` (finite and >= 0: the caller vets them); zero where T or σa is zero.
void emission_from_temperature(const TemperatureTable& table, const float* T_K, long n, float scale, int bands,
                               float* data, std::size_t nc);

// Spectral mode from temperature: the chemiluminescence added to each band.
// `core_rgb` (3 floats a voxel) is emission_core = w × c, c = `rgb_per_radiance` (the
// baker's RGB of unit sheet radiance, its scale included); w = S·δ|∇φ| is recovered by
// projection onto c and spread over the bands by `band_fractions` (the spectrum's share
// in each band) at this render's `scale`: band b gains w · scale · band_fractions[b].
// Nothing is added when c is zero.
void unfold_core_spectrum(const float* core_rgb, long n, const double (&rgb_per_radiance)[3], double scale,
                          const std::vector<double>& band_fractions, float* data, std::size_t nc);

}  // namespace pyre::detail
