// `sparseface eval unlock`: PROTOCOLS.md "Unlock" (eval/eval_unlock.h).
#include <iostream>
#include <memory>

#include "apps/cmd_eval.h"
#include "apps/options.h"
#include "eval/eval_unlock.h"

namespace sparseface::apps {
namespace {

struct UnlockArgs {
  ModelOption model;
  eval::UnlockEvalOptions eval;
  std::string precision = "int8";
  std::string frnet_model, drnet_model, canonical_face, png_dir;
  bool json = false;
};

int run_unlock(UnlockArgs& a) {
  a.eval.precision = a.precision == "fp32" ? NetworkPrecision::kFp32 : NetworkPrecision::kInt8;
  a.eval.frnet_model = a.frnet_model;
  a.eval.drnet_model = a.drnet_model;
  a.eval.canonical_face = a.canonical_face;
  auto model = a.model.load();
  if (!model) return kExitNoModel;
  const FaceSynthesizer synth(*model);
  return print_eval_report("sparseface eval unlock", eval::evaluate_unlock(synth, a.eval), a.json, a.png_dir,
                           eval::write_unlock_png, "image: " + a.png_dir + "/unlock_scores.png");
}

}  // namespace

void add_eval_unlock_command(CLI::App& eval, int& exit_code) {
  auto u = std::make_shared<UnlockArgs>();
  CLI::App* c = eval.add_subcommand(
      "unlock", "Unlock: enrol, genuine and >= 1,000,000 impostor comparisons, FRR at FAR 1/50,000 and 1/1,000,000");
  u->model.add(*c);
  c->add_option("--enrolled", u->eval.test.enrolled, "People enrolled (test)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 100'000u));
  c->add_option("--genuine", u->eval.test.genuine_per_person, "Genuine attempts per enrolled person")
      ->capture_default_str()
      ->check(CLI::Range(1u, 1000u));
  c->add_option("--comparisons", u->eval.test.impostor_comparisons, "Impostor comparisons, at least (test)")
      ->capture_default_str();
  c->add_option("--validation-enrolled", u->eval.validation.enrolled, "People enrolled (validation)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 100'000u));
  c->add_option("--validation-comparisons", u->eval.validation.impostor_comparisons,
                "Impostor comparisons for the thresholds, at least (validation seeds)")
      ->capture_default_str();
  c->add_option("--latency-attempts", u->eval.latency_attempts, "Attempts timed alone on one thread")
      ->capture_default_str();
  c->add_option("--precision", u->precision, "FRNet precision: int8 | fp32")
      ->capture_default_str()
      ->check(CLI::IsMember({"int8", "fp32"}));
  c->add_option("--frnet-model", u->frnet_model, "FRNet model (default: models/frnet/frnet.sfnn, the unlock model)");
  c->add_option("--drnet-model", u->drnet_model, "DRNet model (default: models/drnet/drnet.sfnn)");
  c->add_option("--canonical-face", u->canonical_face, "Canonical face PLY (default: models/frnet/canonical_face.ply)");
  c->add_option("--threads", u->eval.threads, "Worker threads (0: one per core)")->capture_default_str();
  c->add_option("--png", u->png_dir, "Write the score distributions as a PNG here");
  c->add_flag("--json", u->json, "Print the figures as JSON");
  c->add_flag("-q,--quiet", u->eval.quiet, "No progress on stderr");
  c->callback([u, &exit_code] { exit_code = run_unlock(*u); });
}

}  // namespace sparseface::apps
