/// `frdac register`: registers a source file (mesh or cloud) to a target cloud file with the study's
/// first round (registration::register_pair: normals, FPFH, matching, the TEASER-style robust solve
/// with or without scale, ICP, optional affine), or, with --correspondences, the robust solve alone
/// on pairs i -> i. Prints one JSON object (docs/registration.md, "frdac register"); --out writes it
/// atomically. Exit 1 when the registration fails (too few points, no consensus, degenerate).
#include <memory>

#include "command.hpp"
#include "frdac/core/io.hpp"
#include "frdac/registration/pairwise.hpp"
#include "register_inputs.hpp"

namespace {

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("register", "Register a source mesh/cloud file to a target cloud file");
  struct Options {
    frdac::cli::RegisterInputOptions in;
    std::string out;
    std::uint64_t seed = 1;
  };
  auto o = std::make_shared<Options>();
  frdac::cli::add_register_input_options(c, o->in, true);
  c->add_option("--seed", o->seed, "seed of the samples and the solver")->check(frdac::cli::seed_range());
  c->add_option("--out", o->out, "also write the JSON object to this file (atomically)");
  c->callback([o] {
    using namespace frdac;
    auto fail = [](const std::string& why) {
      cli::progress("register: " + why);
      throw CLI::RuntimeError(1);
    };
    cli::RegisterInputs in;
    try {
      in = cli::load_register_inputs(o->in, o->seed);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    const registration::PairwiseResult r = registration::register_pair(in.source, in.target, in.config);
    nlohmann::json j = nlohmann::json::parse(registration::to_json(r, in.config));
    j["source"] = o->in.source;
    j["target"] = o->in.target;
    j["units"] = o->in.units;
    j["parameters"]["voxel_auto"] = in.voxel_auto;
    j["source_points_read"] = in.source.size();
    j["target_points_read"] = in.target.size();
    if (!o->out.empty()) {
      try {
        write_file_atomic(o->out, j.dump(2) + "\n");
      } catch (const std::exception& e) {
        cli::print_json(j);
        fail(e.what());
      }
    }
    cli::print_json(j);
    if (!r.ok) fail("no registration: " + r.status + (r.reason.empty() ? "" : " (" + r.reason + ")"));
  });
}

}  // namespace
FRDAC_REGISTER_COMMAND(add);
