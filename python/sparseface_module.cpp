// pybind11 bindings: sequences, registration pairs with coordinate maps and
// ground truth, and recognition scans, as numpy arrays. Every call does its
// C++ work with the GIL released and only builds arrays while holding it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <cstring>
#include <span>
#include <memory>
#include <stdexcept>

#include "geometry/coordinate_map.h"
#include "geometry/frame_points.h"
#include "synth/face.h"
#include "common/random.h"
#include "synth/recognition_sets.h"
#include "synth/registration_sets.h"
#include "synth/canonical_face.h"
#include "eval/recognition_inputs.h"
#include "io/ply.h"

namespace py = pybind11;
using namespace sparseface;

namespace {

struct MapParams {
  int size = 256;
  float extent_mm = 200.0f;
  bool fill = true;
  float sigma_mm = FillOptions{}.sigma_mm;
  MapGeometry geometry(const Eigen::Vector3f& center) const {
    MapGeometry g;
    g.width = g.height = size;
    g.pixel_mm = extent_mm / static_cast<float>(size);
    g.center = center;
    return g;
  }
  FillOptions fill_options() const {
    FillOptions f;
    f.fill = fill;
    f.sigma_mm = sigma_mm;
    return f;
  }
};

template <typename T>
py::array_t<T> to_array(const T* data, std::vector<py::ssize_t> shape) {
  py::array_t<T> a(shape);
  std::memcpy(a.mutable_data(), data, static_cast<std::size_t>(a.size()) * sizeof(T));
  return a;
}

py::array_t<float> points_array(const SparseFrame& f) {
  return to_array(&f.xyz[0][0], {static_cast<py::ssize_t>(f.count), 3});
}
py::array_t<std::uint8_t> flags_array(const SparseFrame& f) {
  return to_array(f.point_flags, {static_cast<py::ssize_t>(f.count)});
}
py::array_t<double> pose_array(const HeadPose& p) {
  const Quaternion q = p.rotation();
  const double v[7] = {q.w, q.x, q.y, q.z, p.translation.x(), p.translation.y(), p.translation.z()};
  return to_array(v, {7});
}

// Source and target maps stacked as 6 channels (source x, y, z, target x, y, z).
struct PairMaps {
  std::vector<float> maps;          // 6 * H * W
  std::vector<std::uint8_t> masks;  // 2 * H * W
};

void fill_pair_maps(const PairRecord& pair, const MapParams& m, float* maps, std::uint8_t* masks) {
  const MapGeometry g = m.geometry(pair.centroid.cast<float>());
  const std::size_t plane = static_cast<std::size_t>(m.size) * m.size;
  int k = 0;
  for (const SparseFrame* f : {&pair.source, &pair.target}) {
    const CoordinateMap map = make_coordinate_map(frame_points(*f), g, m.fill_options());
    std::memcpy(maps + (3 * k + 0) * plane, map.x.data(), plane * sizeof(float));
    std::memcpy(maps + (3 * k + 1) * plane, map.y.data(), plane * sizeof(float));
    std::memcpy(maps + (3 * k + 2) * plane, map.z.data(), plane * sizeof(float));
    std::memcpy(masks + k * plane, map.mask.data(), plane);
    ++k;
  }
}

py::array_t<double> truth_array(const PairRecord& p) {
  const double v[7] = {p.truth.rotation.w,      p.truth.rotation.x,      p.truth.rotation.y,     p.truth.rotation.z,
                       p.truth.translation.x(), p.truth.translation.y(), p.truth.translation.z()};
  return to_array(v, {7});
}

RegistrationSet parse_set(const std::string& name) {
  auto set = parse_registration_set(name);
  if (!set) throw py::value_error("set must be 'standard' or 'difficult', not '" + name + "'");
  return *set;
}

template <typename T>
T unwrap(Result<T>&& r) {
  if (!r) throw std::runtime_error(r.error().message);
  return std::move(r).value();
}

RecognitionEntry parse_entry(const py::dict& entry) {
  RecognitionEntry e;
  e.identity_seed = entry["identity_seed"].cast<std::uint64_t>();
  e.scan = entry.contains("scan") ? entry["scan"].cast<std::uint32_t>() : 0;
  if (entry.contains("expression")) {
    auto x = parse_named_expression(entry["expression"].cast<std::string>());
    if (!x) throw py::value_error("unknown expression");
    e.expression = *x;
  }
  e.intensity = entry.contains("intensity") ? entry["intensity"].cast<float>() : 0.0f;
  if (entry.contains("roll")) e.base_pose.roll = entry["roll"].cast<double>();
  if (entry.contains("pitch")) e.base_pose.pitch = entry["pitch"].cast<double>();
  if (entry.contains("yaw")) e.base_pose.yaw = entry["yaw"].cast<double>();
  if (entry.contains("occluder")) {
    auto o = parse_occluder(entry["occluder"].cast<std::string>());
    if (!o) throw py::value_error("unknown occluder");
    e.occluder = *o;
  }
  return e;
}

class PySynthesizer {
 public:
  PySynthesizer(std::optional<std::string> facemodel, double noise_sigma, std::uint32_t noisy_percent, double cell_size,
                double crop_radius, std::uint32_t frames) {
    auto model = load_face_model(
        resolve_facemodel_dir(facemodel ? std::optional<std::filesystem::path>(*facemodel) : std::nullopt));
    if (!model) throw std::runtime_error(model.error().message);
    model_ = std::make_unique<FaceModel>(std::move(model).value());
    SynthOptions options;
    options.sampling.noise_sigma_mm = noise_sigma;
    options.sampling.noisy_percent = noisy_percent;
    options.sampling.cell_size = cell_size;
    options.crop_radius_mm = crop_radius;
    protocol_.frames = frames;
    synth_ = std::make_unique<FaceSynthesizer>(*model_, options);
  }

  py::dict sequence(std::uint64_t identity, std::uint32_t scan) const {
    SequenceRecord r;
    {
      py::gil_scoped_release release;
      r = unwrap(make_protocol_sequence(*synth_, identity, scan, protocol_));
    }
    return sequence_dict(r);
  }

  py::dict registration_pair(std::uint64_t identity, const std::string& set, int map_size, float map_extent,
                             bool fill) const {
    const MapParams m{map_size, map_extent, fill};
    const std::size_t plane = static_cast<std::size_t>(map_size) * map_size;
    PairRecord pair;
    PairMaps maps{std::vector<float>(6 * plane), std::vector<std::uint8_t>(2 * plane)};
    {
      py::gil_scoped_release release;
      pair = unwrap(make_registration_pair(*synth_, parse_set(set), identity, protocol_));
      fill_pair_maps(pair, m, maps.maps.data(), maps.masks.data());
    }
    py::dict d;
    d["identity_seed"] = pair.identity_seed;
    d["source_points"] = points_array(pair.source);
    d["target_points"] = points_array(pair.target);
    d["source_flags"] = flags_array(pair.source);
    d["target_flags"] = flags_array(pair.target);
    d["maps"] = to_array(maps.maps.data(), {6, map_size, map_size});
    d["masks"] = to_array(maps.masks.data(), {2, map_size, map_size});
    d["truth"] = truth_array(pair);
    d["centroid"] = to_array(pair.centroid.data(), {3});
    d["source_pose"] = pose_array(pair.source_pose);
    d["target_pose"] = pose_array(pair.target_pose);
    return d;
  }

  // A batch for training: maps (N, 6, H, W) float32, masks (N, 2, H, W),
  // truth (N, 7) = (qw, qx, qy, qz, tx, ty, tz).
  py::dict registration_batch(std::vector<std::uint64_t> identities, const std::string& set, int map_size,
                              float map_extent, bool fill) const {
    const MapParams m{map_size, map_extent, fill};
    const std::size_t plane = static_cast<std::size_t>(map_size) * map_size, n = identities.size();
    std::vector<float> maps(n * 6 * plane);
    std::vector<std::uint8_t> masks(n * 2 * plane);
    std::vector<double> truth(n * 7);
    {
      py::gil_scoped_release release;
      const RegistrationSet s = parse_set(set);
      for (std::size_t i = 0; i < n; ++i) {
        const PairRecord pair = unwrap(make_registration_pair(*synth_, s, identities[i], protocol_));
        fill_pair_maps(pair, m, maps.data() + i * 6 * plane, masks.data() + i * 2 * plane);
        const double v[7] = {pair.truth.rotation.w,     pair.truth.rotation.x,      pair.truth.rotation.y,
                             pair.truth.rotation.z,     pair.truth.translation.x(), pair.truth.translation.y(),
                             pair.truth.translation.z()};
        std::copy(v, v + 7, truth.data() + 7 * i);
      }
    }
    const auto N = static_cast<py::ssize_t>(n);
    py::dict d;
    d["maps"] = to_array(maps.data(), {N, 6, map_size, map_size});
    d["masks"] = to_array(masks.data(), {N, 2, map_size, map_size});
    d["truth"] = to_array(truth.data(), {N, 7});
    return d;
  }

  // A recognition scan: the dense scan (setting H) and the sparse sequence
  // (settings F, L, S) of one entry, the dense depth map centred on the
  // reference frame's centroid.
  py::dict recognition_scan(const py::dict& entry, int map_size, float map_extent, bool sequence) const {
    const RecognitionEntry e = parse_entry(entry);
    const MapParams m{map_size, map_extent, true};
    DenseScan dense;
    DepthMap depth;
    SequenceRecord seq;
    {
      py::gil_scoped_release release;
      dense = make_recognition_dense_scan(*synth_, e);
      if (sequence) seq = unwrap(make_recognition_sequence(*synth_, e, protocol_));
      const Eigen::Vector3f center = PointCloud{dense.points}.centroid().cast<float>();
      depth = make_depth_map(dense.points, m.geometry(center), m.fill_options());
    }
    py::dict d;
    d["dense_points"] = to_array(dense.points.empty() ? nullptr : dense.points[0].data(),
                                 {static_cast<py::ssize_t>(dense.points.size()), 3});
    d["depth"] = to_array(depth.depth.data(), {map_size, map_size});
    d["depth_mask"] = to_array(depth.mask.data(), {map_size, map_size});
    if (sequence) d["sequence"] = sequence_dict(seq);
    return d;
  }

  std::size_t vertex_count() const { return model_->vertex_count; }

  // The canonical face recognition aligns to (synth/canonical_face.h), as PLY.
  std::size_t write_canonical_face(const std::string& path, int pixel_step) const {
    const std::vector<Eigen::Vector3f> points = canonical_face_points(*synth_, pixel_step);
    if (Status s = write_ply(path, points); !s) throw std::runtime_error(s.error().message);
    return points.size();
  }

  const FaceSynthesizer& synthesizer() const { return *synth_; }

 private:
  static py::dict sequence_dict(const SequenceRecord& r) {
    py::list points, flags, poses;
    for (std::size_t k = 0; k < r.frames.size(); ++k) {
      points.append(points_array(r.frames[k]));
      flags.append(flags_array(r.frames[k]));
      poses.append(pose_array(r.poses[k]));
    }
    py::dict d;
    d["identity_seed"] = r.identity_seed;
    d["scan"] = r.scan;
    d["points"] = points;
    d["flags"] = flags;
    d["poses"] = poses;
    return d;
  }

  std::unique_ptr<FaceModel> model_;
  std::unique_ptr<FaceSynthesizer> synth_;
  RegistrationProtocol protocol_;
};

// FRNet's inputs of recognition entries in every setting
// (eval/recognition_inputs.h): the product's registration, fusion, alignment
// and rendering, so training sees what runs.
class PyRecognitionInputs {
 public:
  PyRecognitionInputs(const PySynthesizer& synth, const std::string& drnet_model, const std::string& canonical_face,
                      int map_size, bool dense, bool sequence, const std::string& pose)
      : synth_(&synth) {
    eval::RecognitionInputOptions o;
    if (pose != "canonical" && pose != "centroid") throw py::value_error("pose must be 'canonical' or 'centroid'");
    o.pose = pose == "canonical" ? eval::PoseHandling::kCanonical : eval::PoseHandling::kCentroid;
    o.drnet_model = drnet_model;
    o.canonical_face = canonical_face;
    o.map.size = map_size;
    o.dense = dense;
    o.sequence = sequence;
    builder_ = std::make_unique<eval::RecognitionInputBuilder>(
        unwrap(eval::RecognitionInputBuilder::create(synth.synthesizer(), o)));
  }

  py::dict inputs(const py::dict& entry) {
    const RecognitionEntry e = parse_entry(entry);
    {
      py::gil_scoped_release release;
      if (Status s = builder_->build(e, out_); !s) throw std::runtime_error(s.error().message);
    }
    const py::ssize_t n = builder_->options().map.size;
    py::dict d;
    if (builder_->options().dense) {
      d["H"] = to_array(out_.dense.data(), {1, n, n});
      d["H_fitness"] = out_.dense_map.alignment.fine.fitness;
    }
    if (builder_->options().sequence) {
      d["F"] = to_array(out_.fused.data(), {1, n, n});
      d["L"] = to_array(out_.single.data(), {1, n, n});
      const auto frames = static_cast<py::ssize_t>(out_.stacked.size() / (static_cast<std::size_t>(n) * n));
      d["S"] = to_array(out_.stacked.data(), {frames, n, n});
      d["fused"] = out_.burst.verdict == BurstVerdict::kFused;
      d["trusted"] = out_.burst.trusted;
      d["fused_points"] = out_.fused_points;
      d["F_fitness"] = out_.fused_map.alignment.fine.fitness;
      d["F_accepted"] = out_.fused_map.alignment.accepted;
      d["L_fitness"] = out_.single_map.alignment.fine.fitness;
    }
    return d;
  }

 private:
  const PySynthesizer* synth_;  // kept alive by py::keep_alive
  std::unique_ptr<eval::RecognitionInputBuilder> builder_;
  eval::RecognitionInputs out_;
};

py::list recognition_set_entries(const RecognitionSet& set, bool gallery) {
  py::list out;
  for (const RecognitionEntry& e : gallery ? set.gallery : set.probes) {
    py::dict d;
    d["subject"] = e.subject;
    d["identity_seed"] = e.identity_seed;
    d["scan"] = e.scan;
    d["expression"] = std::string(to_string(e.expression));
    d["intensity"] = e.intensity;
    d["roll"] = e.base_pose.roll;
    d["pitch"] = e.base_pose.pitch;
    d["yaw"] = e.base_pose.yaw;
    d["occluder"] = std::string(to_string(e.occluder));
    out.append(d);
  }
  return out;
}

py::dict set_dict(const RecognitionSet& set) {
  py::dict d;
  d["name"] = set.name;
  d["identities"] = set.identities;
  d["gallery"] = recognition_set_entries(set, true);
  d["probes"] = recognition_set_entries(set, false);
  return d;
}

}  // namespace

PYBIND11_MODULE(_sparseface, m) {
  m.doc() = "sparseface synthetic data (PROTOCOLS.md), deterministic per seed";

  m.def(
      "identity_weights", [](std::uint64_t seed) { return identity_weights(seed); }, py::arg("seed"),
      "The protocol's 100 identity weights of an identity seed");
  m.def(
      "rng_outputs",
      [](std::uint64_t seed, int n) {
        ProtocolRng rng(seed);
        std::vector<std::uint64_t> out(static_cast<std::size_t>(n));
        for (auto& v : out) v = rng.next();
        return out;
      },
      py::arg("seed"), py::arg("n") = 3, "The first n outputs of the protocol's generator");
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "points are read in place as (N, 3)");
  // Coordinate map of any points (N, 3) float32: training builds the second
  // pass's input (a source moved by a first estimate) with the same rules
  // the pipeline uses at run time.
  m.def(
      "coordinate_map",
      [](py::array_t<float, py::array::c_style | py::array::forcecast> points, std::array<float, 3> center,
         int map_size, float map_extent, bool fill) {
        if (points.ndim() != 2 || points.shape(1) != 3) throw py::value_error("points must have shape (N, 3)");
        if (map_size < 1 || map_size > 4096) throw py::value_error("map_size must be 1..4096");
        const MapParams params{map_size, map_extent, fill};
        const std::size_t plane = static_cast<std::size_t>(map_size) * map_size;
        std::vector<float> maps(3 * plane);
        std::vector<std::uint8_t> mask(plane);
        {
          const auto* data = reinterpret_cast<const Eigen::Vector3f*>(points.data());
          const std::span<const Eigen::Vector3f> pts(data, static_cast<std::size_t>(points.shape(0)));
          py::gil_scoped_release release;
          const CoordinateMap map = make_coordinate_map(
              pts, params.geometry(Eigen::Vector3f(center[0], center[1], center[2])), params.fill_options());
          std::memcpy(maps.data(), map.x.data(), plane * sizeof(float));
          std::memcpy(maps.data() + plane, map.y.data(), plane * sizeof(float));
          std::memcpy(maps.data() + 2 * plane, map.z.data(), plane * sizeof(float));
          std::memcpy(mask.data(), map.mask.data(), plane);
        }
        py::tuple out(2);
        out[0] = to_array(maps.data(), {3, map_size, map_size});
        out[1] = to_array(mask.data(), {map_size, map_size});
        return out;
      },
      py::arg("points"), py::arg("center"), py::arg("map_size") = 256, py::arg("map_extent") = 200.0f,
      py::arg("fill") = true, "Coordinate map (3, H, W) and mask (H, W) of points (N, 3) about center");
  m.def("scan_seed", &scan_seed, py::arg("identity_seed"), py::arg("scan"), py::arg("purpose"));
  m.def(
      "recognition_set",
      [](const std::string& name) {
        auto set = make_recognition_set(name);
        if (!set) throw py::value_error("set must be B, C or U");
        return set_dict(*set);
      },
      py::arg("name"), "Gallery and probe lists of recognition set B, C or U");
  m.def(
      "recognition_training_set",
      [](std::uint64_t first, std::uint32_t identities, std::uint32_t scans) {
        return set_dict(make_recognition_training_set(first, identities, scans));
      },
      py::arg("first_identity") = 0, py::arg("identities") = 888, py::arg("scans") = 15);

  py::class_<PySynthesizer>(m, "Synthesizer")
      .def(py::init<std::optional<std::string>, double, std::uint32_t, double, double, std::uint32_t>(),
           py::arg("facemodel") = py::none(), py::arg("noise_sigma") = 2.0, py::arg("noisy_percent") = 10,
           py::arg("cell_size") = 0.0125, py::arg("crop_radius") = 95.0, py::arg("frames") = 6)
      .def("sequence", &PySynthesizer::sequence, py::arg("identity_seed"), py::arg("scan") = 0,
           "A protocol sequence: points/flags/poses per frame (pose = qw qx qy qz tx ty tz about (0,0,300))")
      .def("registration_pair", &PySynthesizer::registration_pair, py::arg("identity_seed"),
           py::arg("set") = "standard", py::arg("map_size") = 256, py::arg("map_extent") = 200.0f,
           py::arg("fill") = true,
           "A registration pair with its coordinate maps (6, H, W) and ground truth (qw qx qy qz tx ty tz)")
      .def("registration_batch", &PySynthesizer::registration_batch, py::arg("identity_seeds"),
           py::arg("set") = "standard", py::arg("map_size") = 256, py::arg("map_extent") = 200.0f,
           py::arg("fill") = true, "Many pairs stacked: maps (N, 6, H, W), masks (N, 2, H, W), truth (N, 7)")
      .def("recognition_scan", &PySynthesizer::recognition_scan, py::arg("entry"), py::arg("map_size") = 256,
           py::arg("map_extent") = 200.0f, py::arg("sequence") = false,
           "Dense scan, its depth map and optionally the sparse sequence of a recognition-set entry")
      .def("write_canonical_face", &PySynthesizer::write_canonical_face, py::arg("path"), py::arg("pixel_step") = 4,
           "Writes the canonical face (mean face, standard pose) as PLY; returns its point count")
      .def_property_readonly("vertex_count", &PySynthesizer::vertex_count);

  py::class_<PyRecognitionInputs>(m, "RecognitionInputs")
      .def(
          py::init<const PySynthesizer&, const std::string&, const std::string&, int, bool, bool, const std::string&>(),
          py::arg("synthesizer"), py::arg("drnet_model") = "", py::arg("canonical_face") = "", py::arg("map_size") = 64,
          py::arg("dense") = true, py::arg("sequence") = true, py::arg("pose") = "canonical", py::keep_alive<1, 2>())
      .def("inputs", &PyRecognitionInputs::inputs, py::arg("entry"),
           "FRNet inputs of one entry: F, H, L (1, S, S), S (6, S, S) and registration/alignment diagnostics");
}
