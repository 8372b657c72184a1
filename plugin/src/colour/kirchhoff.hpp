#pragma once
// Kirchhoff's law for gas in local thermodynamic equilibrium: the emission per unit
// path is the absorption coefficient times the black body, e = σa·B(T) (Nilsson &
// Kinner 2013 Eq. 1; Nguyen et al. 2002 Sec. 5). The one place pyre turns temperature
// into emission: the baker (XYZ and band grids) and the render medium's spectral mode
// (bands from `temperature`) both call it.
//
// T_K must be finite and >= 0. Callers vet their grids first: a non-finite or negative
// temperature or density is exit 5, naming the file, the grid, the count and the first
// voxel (the render medium's require_valid, the baker's survey).
#include "pyre/colour/temperature_table.hpp"

namespace pyre {

// out[c] = sigma_a · B_c(T_K) for each channel c of `table` (black-body XYZ, or band
// integrals of L_λ); `sigma_a` may carry a unit or exposure scale.
inline void kirchhoff_emission(const TemperatureTable& table, float T_K, float sigma_a, float* out) {
    const int channels = table.channels();
    if (channels == 3) table.lookup_xyz(T_K, out);
    else table.lookup(T_K, out);
    for (int c = 0; c < channels; ++c) out[c] *= sigma_a;
}

}  // namespace pyre
