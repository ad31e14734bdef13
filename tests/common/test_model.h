// The face model, loaded once per test binary (27 MB, SHA-256 checked).
#pragma once

#include <gtest/gtest.h>

#include "synth/face_model.h"

namespace sparseface::testing {

inline const FaceModel& face_model() {
  static const FaceModel model = [] {
    auto loaded = load_face_model(resolve_facemodel_dir(std::nullopt));
    if (!loaded) {
      ADD_FAILURE() << loaded.error().message;
      return FaceModel{};
    }
    return std::move(loaded).value();
  }();
  return model;
}

}  // namespace sparseface::testing
