// Options shared by the sparseface tools: where the face model is, the
// protocol's synthesis parameters, and progress reporting.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "geometry/map_geometry.h"
#include "synth/face_model.h"
#include "synth/registration_sets.h"
#include "synth/synthesizer.h"

namespace sparseface::apps {

// Exit codes scripts can rely on.
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,  // the job ran and failed (bad input, I/O)
  kExitUsage = 2,    // bad command line (CLI11 also uses 2..)
  kExitNoModel = 3,  // the face model is missing or fails its checks
};

struct ModelOption {
  std::string dir;  // empty: SPARSEFACE_FACEMODEL or the default
  void add(CLI::App& app);
  // Loads the model or prints why not.
  std::optional<FaceModel> load() const;
};

// Every protocol parameter of PROTOCOLS.md as an option defaulting to it.
struct ProtocolOptions {
  SynthOptions synth;
  RegistrationProtocol registration;
  void add(CLI::App& app);
};

struct MapOptions {
  int size = 256;
  float extent_mm = 200.0f;
  void add(CLI::App& app);
  MapGeometry geometry(const Eigen::Vector3f& center) const;
};

}  // namespace sparseface::apps
