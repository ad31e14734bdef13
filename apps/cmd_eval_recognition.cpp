// `sparseface eval recognition`: PROTOCOLS.md "Recognition" (eval/eval_recognition.h).
#include <iostream>
#include <memory>

#include "apps/cmd_eval.h"
#include "apps/options.h"
#include "eval/eval_recognition.h"

namespace sparseface::apps {
namespace {

struct RecognitionArgs {
  ModelOption model;
  eval::RecognitionEvalOptions eval;
  std::vector<std::string> settings;
  std::string precision = "both";
  std::string png_dir;
  std::string drnet_model;
  std::string canonical_face;
  std::string model_dir;
  std::string pose = "canonical";
  bool no_baseline = false;
  bool json = false;
};

int run_recognition(RecognitionArgs& a) {
  for (const std::string& s : a.settings) {
    auto setting = eval::parse_recognition_setting(s);
    if (!setting) {
      std::cerr << "sparseface eval recognition: unknown setting '" << s << "' (F, H, Hf, L or S)\n";
      return kExitUsage;
    }
    a.eval.settings.push_back(*setting);
  }
  a.eval.int8 = a.precision != "fp32";
  a.eval.fp32 = a.precision != "int8";
  a.eval.baseline = !a.no_baseline;
  a.eval.model_dir = a.model_dir;
  a.eval.inputs.drnet_model = a.drnet_model;
  a.eval.inputs.canonical_face = a.canonical_face;
  a.eval.inputs.pose = a.pose == "centroid" ? eval::PoseHandling::kCentroid : eval::PoseHandling::kCanonical;
  auto model = a.model.load();
  if (!model) return kExitNoModel;
  const FaceSynthesizer synth(*model);
  auto report = eval::evaluate_recognition(synth, a.eval);
  const std::string images = "images: " + a.png_dir + "/recognition_" + a.eval.set + "_{cmc,roc}.png";
  return print_eval_report("sparseface eval recognition", report, a.json, a.png_dir, eval::write_recognition_pngs,
                           images);
}

}  // namespace

void add_eval_recognition_command(CLI::App& eval, int& exit_code) {
  auto rec = std::make_shared<RecognitionArgs>();
  CLI::App* r = eval.add_subcommand(
      "recognition", "Recognition (Tables 4 and 5): FRNet in settings F, H, Hf, L, S and a baseline on set B, C or U");
  rec->model.add(*r);
  r->add_option("--set", rec->eval.set, "B | C | U")->capture_default_str()->check(CLI::IsMember({"B", "C", "U"}));
  r->add_option("--setting", rec->settings, "F, H, Hf, L, S, comma-separated (default: all five)")->delimiter(',');
  r->add_option("--precision", rec->precision, "int8 | fp32 | both")
      ->capture_default_str()
      ->check(CLI::IsMember({"int8", "fp32", "both"}));
  r->add_option("--models", rec->model_dir, "Directory of frnet_<setting>.sfnn (default: models/frnet)");
  r->add_option("--drnet-model", rec->drnet_model, "DRNet model for the bursts (default: models/drnet/drnet.sfnn)");
  r->add_option("--canonical-face", rec->canonical_face,
                "Canonical face PLY (default: models/frnet/canonical_face.ply)");
  r->add_option("--map-size", rec->eval.inputs.map.size, "Depth map pixels across (the networks' input)")
      ->capture_default_str()
      ->check(CLI::Range(8, 1024));
  r->add_option("--probes", rec->eval.max_probes, "Only the first N probes (0: all)")->capture_default_str();
  r->add_option("--threads", rec->eval.threads, "Worker threads (0: one per core)")->capture_default_str();
  r->add_option("--pose", rec->pose,
                "canonical: every cloud aligned to the canonical face (the product); centroid: posed as the sensor "
                "saw it, for networks trained that way (the pose-handling ablation)")
      ->capture_default_str()
      ->check(CLI::IsMember({"canonical", "centroid"}));
  r->add_flag("--no-baseline", rec->no_baseline, "Skip the depth-rms baseline");
  r->add_option("--png", rec->png_dir, "Write the CMC and ROC curves as PNGs here");
  r->add_flag("--json", rec->json, "Print the figures as JSON");
  r->add_flag("-q,--quiet", rec->eval.quiet, "No progress on stderr");
  r->callback([rec, &exit_code] { exit_code = run_recognition(*rec); });
}

}  // namespace sparseface::apps
