#include "apps/options.h"

#include <iostream>

namespace sparseface::apps {

void ModelOption::add(CLI::App& app) {
  app.add_option("--facemodel", dir,
                 "Directory of the ICT face model (default: $SPARSEFACE_FACEMODEL, else ../shared/facemodel)");
}

std::optional<FaceModel> ModelOption::load() const {
  const std::filesystem::path path =
      resolve_facemodel_dir(dir.empty() ? std::nullopt : std::optional<std::filesystem::path>(dir));
  auto model = load_face_model(path);
  if (!model) {
    std::cerr << "sparseface: " << model.error().message << "\n";
    return std::nullopt;
  }
  return std::move(model).value();
}

void ProtocolOptions::add(CLI::App& app) {
  auto& s = synth;
  auto& r = registration;
  app.add_option("--focal", s.camera.focal_px, "Focal length of the pinhole camera, pixels")->capture_default_str();
  app.add_option("--crop-radius", s.crop_radius_mm, "Crop sphere radius about the placement nose tip, mm")
      ->capture_default_str();
  app.add_option("--noise-sigma", s.sampling.noise_sigma_mm, "Noise along the ray, standard deviation, mm")
      ->capture_default_str();
  app.add_option("--noisy-percent", s.sampling.noisy_percent, "Share of dense points made noisy, percent")
      ->capture_default_str();
  app.add_option("--cell-size", s.sampling.cell_size, "Sampling cell side, normalised image units")
      ->capture_default_str();
  app.add_option("--frames", r.frames, "Frames per sequence")->capture_default_str()->check(CLI::Range(1u, 64u));
  app.add_option("--roll", r.poses.roll_deg, "Roll range +-, degrees")->capture_default_str();
  app.add_option("--pitch", r.poses.pitch_deg, "Pitch range +-, degrees")->capture_default_str();
  app.add_option("--yaw", r.poses.yaw_deg, "Yaw range +-, degrees")->capture_default_str();
  app.add_option("--translation", r.poses.translation_mm, "Translation range +- per axis, mm")->capture_default_str();
  app.add_option("--difficult-roll-min", r.difficult.roll_min_deg, "Difficult set |roll| minimum, degrees")
      ->capture_default_str();
  app.add_option("--difficult-roll-max", r.difficult.roll_max_deg, "Difficult set |roll| maximum, degrees")
      ->capture_default_str();
  app.add_option("--difficult-yaw-min", r.difficult.yaw_min_deg, "Difficult set |yaw| minimum, degrees")
      ->capture_default_str();
  app.add_option("--difficult-yaw-max", r.difficult.yaw_max_deg, "Difficult set |yaw| maximum, degrees")
      ->capture_default_str();
  app.add_option("--difficult-pitch", r.difficult.pitch_deg, "Difficult set pitch range +-, degrees")
      ->capture_default_str();
  app.add_option("--difficult-translation", r.difficult.translation_mm, "Difficult set translation +-, mm")
      ->capture_default_str();
}

void MapOptions::add(CLI::App& app) {
  app.add_option("--map-size", size, "Coordinate/depth map side, pixels")
      ->capture_default_str()
      ->check(CLI::Range(8, 4096));
  app.add_option("--map-extent", extent_mm, "Width the map covers, mm")->capture_default_str();
}

MapGeometry MapOptions::geometry(const Eigen::Vector3f& center) const {
  MapGeometry g;
  g.width = size;
  g.height = size;
  g.pixel_mm = extent_mm / static_cast<float>(size);
  g.center = center;
  return g;
}

}  // namespace sparseface::apps
