// `teleop pki`: the PKI of a secure deployment (docs/security.md, "Making and deploying the
// PKI"; issue 13).
//   teleop pki init DIR [--pairs N] [--days D | --valid-seconds S]
//                       [--data-protection encrypt|sign] [--device-namespace NS] [--force]
//   teleop pki check DIR [--warn-days D]
//   teleop pki renew DIR IDENTITY [--days D]   rotation of one identity
//   teleop pki export DIR IDENTITY OUT     the files one machine needs, and no other key
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/security/pki.hpp"
#include "teleop/util/error.hpp"

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;

struct PkiArgs {
  std::string dir, identity, out, data = "encrypt";
  std::string device_namespace = security::kDefaultDeviceNamespace;
  int pairs = 1;
  double days = 365;
  std::int64_t valid_seconds = 0;  // > 0: instead of days (tests of expiry during a run)
  double warn_days = 1;            // pki check: warn about what expires within this
  bool force = false;
};

int pki_init(const PkiArgs& a) {
  std::error_code ec;
  if (!a.force && fs::exists(fs::path(a.dir) / "ca", ec))
    throw InputError(a.dir +
                     " already holds a PKI (ca/); --force replaces it, and with it every key");
  security::PkiOptions o;
  o.pairs = a.pairs;
  o.days = a.days;
  o.valid_seconds = a.valid_seconds;
  o.ca_days = std::max(o.ca_days, a.days);
  o.data = a.data == "sign" ? security::DataProtection::kSign : security::DataProtection::kEncrypt;
  o.device_namespace = a.device_namespace;
  try {
    const std::vector<std::string> ids = security::init_pki(a.dir, o);
    std::cout << "teleop pki init: " << a.dir << ": identity CA, permissions CA, governance ("
              << a.data << "), " << ids.size() << " identities:";
    for (const std::string& id : ids) std::cout << " " << id;
    std::cout << "\n  device boundary topics under " << a.device_namespace << "; valid ";
    if (a.valid_seconds > 0)
      std::cout << a.valid_seconds << " s";
    else
      std::cout << a.days << " days";
    std::cout << "; the CA keys are in " << (fs::path(a.dir) / "ca").string()
              << " and never leave this machine.\n  Each machine gets `teleop pki export " << a.dir
              << " IDENTITY OUT` (docs/deploy.md §7).\n";
  } catch (const security::SecurityError& e) {
    throw RunError(e.what());  // the credentials are this command's output: exit 1, not 3
  }
  return kExitOk;
}

int pki_check(const PkiArgs& a) {
  std::vector<std::string> ids, warnings;
  const std::vector<std::string> problems = security::check_pki(
      a.dir, ids, -1, &warnings, static_cast<std::int64_t>(a.warn_days * 86400.0));
  for (const std::string& p : problems) std::cout << "FAIL " << p << "\n";
  for (const std::string& w : warnings) std::cout << "WARN " << w << "\n";
  std::cout << "teleop pki check: " << a.dir << ": " << ids.size() << " identities";
  for (const std::string& id : ids) std::cout << " " << id;
  std::cout << "; ";
  if (problems.empty() && warnings.empty())
    std::cout << "all good\n";
  else
    std::cout << problems.size() << " problem(s), " << warnings.size() << " warning(s)\n";
  return problems.empty() ? kExitOk : kExitFailure;
}

int pki_renew(const PkiArgs& a) {
  try {
    security::renew_identity(a.dir, a.identity, a.days);
  } catch (const security::SecurityError& e) {
    throw RunError(e.what());  // the credentials are this command's output: exit 1, not 3
  }
  std::cout << "teleop pki renew: " << a.identity
            << ": a new key, certificate and permissions, valid " << a.days
            << " days; export it again to its machine\n";
  return kExitOk;
}

int pki_export(const PkiArgs& a) {
  try {
    security::export_identity(a.dir, a.identity, a.out);
  } catch (const security::SecurityError& e) {
    throw RunError(e.what());  // the credentials are this command's output: exit 1, not 3
  }
  std::cout << "teleop pki export: " << a.identity << " -> " << a.out
            << " (CA certificates, governance, its certificate, key and permissions)\n";
  return kExitOk;
}

}  // namespace

Action add_pki_command(CLI::App& app) {
  auto a = std::make_shared<PkiArgs>();
  app.require_subcommand(1);
  CLI::App* init = app.add_subcommand(
      "init",
      "make a PKI: identity CA, permissions CA, governance, and per process a key, a "
      "certificate and least-privilege permissions (docs/security.md)");
  init->add_option("DIR", a->dir, "output directory")->required();
  init->add_option("--pairs", a->pairs, "leader/follower pairs (default 1)")
      ->check(CLI::Range(1, 1000));
  CLI::Option* days = init->add_option("--days", a->days,
                                       "validity of the identities and permissions (default 365)")
                          ->check(CLI::Range(0.001, 36500.0));
  init->add_option("--valid-seconds", a->valid_seconds,
                   "validity of the identities and permissions in seconds, instead of --days "
                   "(for tests of credentials that expire during a run)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{86400} * 36500))
      ->excludes(days);
  init->add_option("--data-protection", a->data,
                   "payload protection of every topic: encrypt (the policy, default) or sign "
                   "(readable on the wire; for measuring the cost of encryption)")
      ->check(CLI::IsMember({"encrypt", "sign"}));
  init->add_option("--device-namespace", a->device_namespace,
                   "the device boundary's ROS 2 namespace (the scenario's device.namespace) "
                   "the endpoints' and devices' permissions name (default /teleop)")
      ->check(ros_namespace_validator("NAMESPACE"));
  init->add_flag("--force", a->force, "replace an existing PKI in DIR");
  CLI::App* check =
      app.add_subcommand("check",
                         "verify a PKI: chains, validity, key matches, signatures, and that each "
                         "permissions document grants exactly what its program uses");
  check->add_option("DIR", a->dir, "PKI directory")->required();
  check
      ->add_option("--warn-days", a->warn_days,
                   "warn about certificates and permissions that expire within D days "
                   "(default 1)")
      ->check(CLI::Range(0.0, 36500.0));
  CLI::App* renew = app.add_subcommand(
      "renew",
      "a new key, certificate and permissions for one identity (rotation; the CAs and "
      "the other machines' files stay)");
  renew->add_option("DIR", a->dir, "PKI directory (with ca/)")->required();
  renew->add_option("IDENTITY", a->identity, "leader-N, follower-N, channel, monitor or recorder")
      ->required();
  renew->add_option("--days", a->days, "validity (default 365)")->check(CLI::Range(0.001, 36500.0));
  CLI::App* exp = app.add_subcommand(
      "export", "copy the files one machine needs (no other identity's key, no CA key)");
  exp->add_option("DIR", a->dir, "PKI directory")->required();
  exp->add_option("IDENTITY", a->identity, "leader-N, follower-N, channel, monitor or recorder")
      ->required();
  exp->add_option("OUT", a->out, "output directory")->required();
  return [a, init, check, renew, exp]() {
    if (init->parsed()) return pki_init(*a);
    if (renew->parsed()) return pki_renew(*a);
    if (check->parsed()) return pki_check(*a);
    if (exp->parsed()) return pki_export(*a);
    return kExitUsage;
  };
}

}  // namespace teleop::tools
