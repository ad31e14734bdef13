// Viridis, a perceptually uniform colormap (dark purple -> blue -> green ->
// yellow) that reads correctly in greyscale and for the common kinds of
// colour blindness, unlike a rainbow.
#pragma once

#include <array>
#include <cstdint>

namespace sparseface {

// t in [0, 1] (clamped; NaN counts as 0): 0 = dark purple, 1 = yellow.
std::array<std::uint8_t, 3> viridis(float t);

}  // namespace sparseface
