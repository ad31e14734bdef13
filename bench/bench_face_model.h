// The face model, loaded once per benchmark binary (from --facemodel's
// usual places: SPARSEFACE_FACEMODEL, else ../shared/facemodel); a
// benchmark without it cannot run, so a missing model ends the program.
#pragma once

#include <cstdlib>
#include <iostream>
#include <optional>

#include "synth/face_model.h"

namespace sparseface {

inline const FaceModel& bench_face_model() {
  static const FaceModel m = [] {
    auto loaded = load_face_model(resolve_facemodel_dir(std::nullopt));
    if (!loaded) {
      std::cerr << loaded.error().message << "\n";
      std::exit(1);
    }
    return std::move(loaded).value();
  }();
  return m;
}

}  // namespace sparseface
