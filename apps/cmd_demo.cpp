#include "apps/cmd_demo.h"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <memory>

#include "apps/options.h"
#include "eval/previews.h"
#include "eval/registration_methods.h"
#include "geometry/frame_points.h"
#include "io/dataset_file.h"
#include "io/ply.h"
#include "pipeline/burst_registration.h"
#include "pipeline/nn_inference_network.h"
#include "synth/recognition_sets.h"
#include "synth/registration_sets.h"

namespace sparseface::apps {
namespace {

struct DemoArgs {
  ModelOption model;
  ProtocolOptions protocol;
  MapOptions maps;
  std::string out = "out/demo";
  std::uint64_t first_identity = 0;
  std::uint32_t identities = 3;
  std::string drnet_model = eval::default_drnet_model().string();
};

// One colour per frame of a sequence.
Rgb8 frame_color(std::size_t k) {
  static constexpr Rgb8 kColors[] = {{230, 230, 230}, {230, 80, 60},  {90, 200, 90},
                                     {70, 130, 230},  {230, 200, 60}, {200, 90, 220}};
  return kColors[k % std::size(kColors)];
}

class Writer {
 public:
  explicit Writer(std::filesystem::path dir) : dir_(std::move(dir)) {}
  // Runs a write, records the file or the first error.
  template <typename F>
  void file(const std::string& name, const std::string& what, F&& write) {
    if (!status_) return;
    const std::filesystem::path path = dir_ / name;
    Status s = write(path);
    if (!s) {
      status_ = s;
      return;
    }
    std::cout << "  " << path.string() << "  " << what << "\n";
  }
  const Status& status() const { return status_; }

 private:
  std::filesystem::path dir_;
  Status status_ = ok_status();
};

int run_demo(const DemoArgs& a) {
  auto model = a.model.load();
  if (!model) return kExitNoModel;
  const FaceSynthesizer synth(*model, a.protocol.synth);
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) {
    std::cerr << "sparseface demo: cannot create " << a.out << ": " << ec.message() << "\n";
    return kExitFailure;
  }
  std::cout << "sparseface demo: " << a.identities << " synthetic identities from the ICT face model, written to "
            << a.out << "/\n";
  Writer w(a.out);
  std::optional<BurstRegistration> burst;
  if (auto net = open_inference_network(a.drnet_model, NetworkPrecision::kInt8); net) {
    auto b = BurstRegistration::create(std::move(net).value());
    if (b) burst.emplace(std::move(b).value());
  } else {
    std::cout << "(no DRNet model at " << a.drnet_model << ": " << net.error().message
              << "; skipping the registered burst)\n";
  }
  for (std::uint64_t s = a.first_identity; s < a.first_identity + a.identities; ++s) {
    const std::string id = "identity_" + std::to_string(s);
    std::cout << id << " (identity seed " << s << "):\n";
    const PreparedScan prepared = synth.prepare(registration_scan_spec(synth, s, 0));
    const DenseScan dense = synth.dense_scan(prepared, HeadPose{});
    auto sequence = make_protocol_sequence(synth, s, 0, a.protocol.registration);
    if (!sequence) {
      std::cerr << "sparseface demo: " << sequence.error().message << "\n";
      return kExitFailure;
    }
    const SparseFrame& reference = sequence->frames[0];
    w.file(id + "_dense.ply", "dense frontal scan, " + std::to_string(dense.size()) + " points",
           [&](const auto& p) { return write_ply(p, dense.points); });
    w.file(id + "_frame0.ply",
           "sparse reference frame, " + std::to_string(reference.count) + " points (noisy ones red)",
           [&](const auto& p) { return write_ply(p, reference); });

    // All frames as captured, and all frames moved into the reference pose by
    // their ground truth: what registration and fusion aim for.
    std::vector<Eigen::Vector3f> captured, registered;
    std::vector<Rgb8> colors;
    const RigidTransform to_reference = sequence->poses[0].transform();
    for (std::size_t k = 0; k < sequence->frames.size(); ++k) {
      const RigidTransform back = to_reference * sequence->poses[k].transform().inverse();
      for (const Eigen::Vector3f& p : frame_points(sequence->frames[k])) {
        captured.push_back(p);
        registered.push_back(back.apply(p.cast<double>()).cast<float>());
        colors.push_back(frame_color(k));
      }
    }
    w.file(id + "_sequence.ply",
           std::to_string(sequence->frames.size()) + "-frame sequence as captured, " + std::to_string(captured.size()) +
               " points, one colour per frame",
           [&](const auto& p) { return write_ply(p, captured, colors); });
    w.file(id + "_sequence_registered.ply", "the same frames moved to the reference pose by their ground truth",
           [&](const auto& p) { return write_ply(p, registered, colors); });
    if (burst) {
      // The pipeline's own registration (int8 DRNet, two passes, ICP
      // refinement, quality check), fusion and denoising of the same burst.
      FusedCloud fused;
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = burst->run(sequence->frames, fused);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (!r) {
        std::cerr << "sparseface demo: registration: " << r.error().message << "\n";
        return kExitFailure;
      }
      std::printf("  DRNet burst registration (%.1f ms): %s, %u of %zu frames trusted\n", ms, to_string(r->verdict),
                  r->trusted, sequence->frames.size() - 1);
      for (std::size_t k = 1; k < sequence->frames.size(); ++k) {
        const RigidTransform truth = to_reference * sequence->poses[k].transform().inverse();
        const FrameRegistrationResult& f = r->registration[k];
        std::printf("    frame %zu: error %.2f deg, %.2f mm at the nose tip; quality %.2f%s\n", k,
                    angle_between(truth.rotation, f.transform.rotation) * 180.0 / 3.14159265358979323846,
                    (truth.apply(kPosePivot) - f.transform.apply(kPosePivot)).norm(), f.quality.score,
                    f.quality.trusted ? "" : " (not trusted)");
      }
      std::vector<Rgb8> fused_colors;
      for (std::uint8_t k : fused.frame) fused_colors.push_back(frame_color(k));
      w.file(id + "_sequence_drnet_fused.ply",
             "the burst registered by DRNet, fused and denoised (" + std::to_string(fused.points.size()) + " points, " +
                 std::to_string(fused.denoised) + " depths replaced)",
             [&](const auto& p) { return write_ply(p, fused.points, fused_colors); });
    }

    const Eigen::Vector3f center = PointCloud{frame_points(reference)}.centroid().cast<float>();
    const MapGeometry geometry = a.maps.geometry(center);
    w.file(id + "_frame0_coordinates.png",
           std::to_string(a.maps.size) + " x " + std::to_string(a.maps.size) +
               " coordinate map of the reference frame (x, y, z as R, G, B)",
           [&](const auto& p) {
             return eval::write_coordinate_map_png(p, make_coordinate_map(frame_points(reference), geometry),
                                                   "Coordinate map of the reference frame (" + id + ")",
                                                   geometry.pixel_mm);
           });
    w.file(id + "_frame0_depth.png", "depth map of the reference frame, filled between the sparse points",
           [&](const auto& p) {
             return eval::write_depth_map_png(p, make_depth_map(frame_points(reference), geometry),
                                              "Depth map of the reference frame (" + id + ")", geometry.pixel_mm);
           });
    w.file(id + "_dense_depth.png", "depth map of the dense scan", [&](const auto& p) {
      return eval::write_depth_map_png(p, make_depth_map(dense.points, geometry),
                                       "Depth map of the dense scan (" + id + ")", geometry.pixel_mm);
    });
    w.file(id + "_sequence.sfd", "the sequence with its ground-truth poses (sparseface dataset file)",
           [&](const auto& p) { return write_sequences(p, std::span(&*sequence, 1)); });
  }

  // One scan with an expression and an occluder, to show what the recognition sets vary.
  RecognitionEntry entry;
  entry.identity_seed = a.first_identity;
  entry.scan = 1;
  entry.expression = NamedExpression::kSurprise;
  entry.intensity = 1.0f;
  entry.occluder = OccluderKind::kGlasses;
  const DenseScan occluded = make_recognition_dense_scan(synth, entry);
  std::vector<Rgb8> colors;
  for (Surface s : occluded.surface)
    colors.push_back(s == Surface::kOccluder ? Rgb8{70, 130, 230} : Rgb8{220, 220, 220});
  w.file("identity_" + std::to_string(a.first_identity) + "_surprise_glasses_dense.ply",
         "dense scan with the 'surprise' expression and glasses (blue)",
         [&](const auto& p) { return write_ply(p, occluded.points, colors); });

  if (!w.status()) {
    std::cerr << "sparseface demo: " << w.status().error().message << "\n";
    return kExitFailure;
  }
  std::cout << "Open the .ply files in MeshLab or Open3D, the .png files in any viewer.\n";
  return kExitOk;
}

}  // namespace

void add_demo_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* demo = app.add_subcommand("demo", "Make a few identities and write PLY/PNG views of each stage's data");
  args->model.add(*demo);
  args->protocol.add(*demo);
  args->maps.add(*demo);
  demo->add_option("-o,--out", args->out, "Output directory")->capture_default_str();
  demo->add_option("--first-identity", args->first_identity, "First identity seed")->capture_default_str();
  demo->add_option("--drnet-model", args->drnet_model, "DRNet model for the registered burst")->capture_default_str();
  demo->add_option("--identities", args->identities, "How many identities")
      ->capture_default_str()
      ->check(CLI::Range(1u, 100u));
  demo->callback([args, &exit_code] { exit_code = run_demo(*args); });
}

}  // namespace sparseface::apps
