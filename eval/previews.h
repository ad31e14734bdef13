// PLY and PNG views of synthetic data, for people to look at.
#pragma once

#include <filesystem>
#include <string>

#include "geometry/map_geometry.h"
#include "common/result.h"
#include "geometry/coordinate_map.h"
#include "io/records.h"
#include "synth/render.h"

namespace sparseface::eval {

// <dir>/pair_<identity>_{source,target,source_on_target}.ply and the two
// coordinate maps as PNG: `maps` gives their size and scale, centred on the
// target centroid.
Status write_pair_previews(const std::filesystem::path& dir, const PairRecord& pair, const MapGeometry& maps);

// A coordinate map as an RGB PNG (x, y, z scaled to R, G, B over the mask)
// under `title`, its axes in mm at `pixel_mm` a pixel, and a legend.
Status write_coordinate_map_png(const std::filesystem::path& path, const CoordinateMap& map, const std::string& title,
                                float pixel_mm);
// A depth map as a colour PNG (near = warm), unmeasured/unfilled black,
// with its colour bar in mm.
Status write_depth_map_png(const std::filesystem::path& path, const DepthMap& map, const std::string& title,
                           float pixel_mm);

}  // namespace sparseface::eval
