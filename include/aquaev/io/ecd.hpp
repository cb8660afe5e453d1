#pragma once
/// \file Event Camera Dataset (Mueggler et al.) extras: its calib.txt.

#include <string>

#include "aquaev/core/camera.hpp"

namespace aquaev::io {

/// Reads an ECD calib.txt (one line: fx fy cx cy k1 k2 p1 p2 k3) into a pinhole-radtan camera.
/// The file carries no image size: pass it (the dataset's DAVIS240C is 240 x 180).
/// Throws InputError naming the file when it is missing or malformed.
PinholeRadtan read_ecd_calibration(const std::string& path, int width = 240, int height = 180);

}  // namespace aquaev::io
